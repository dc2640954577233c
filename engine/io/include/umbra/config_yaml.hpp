// The engine configuration as YAML: `umbra config` prints it, `--config
// FILE.yaml` reads it back (yaml-cpp; part of the io component).
#pragma once

#include <string>

#include "umbra/config.hpp"

namespace umbra {

// YAML with one commented line per parameter.
std::string config_to_yaml(const EngineConfig& c);
// Throws InputError (file, line) for unknown keys or bad values.
EngineConfig config_from_yaml_file(const std::string& path);
// The same for YAML text; `name` is used in messages in place of a file path.
EngineConfig config_from_yaml_string(const std::string& yaml, const std::string& name);

}  // namespace umbra
