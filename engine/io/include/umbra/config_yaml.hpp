// The engine configuration as YAML: `umbra config` prints it, `--config
// FILE.yaml` reads it back (yaml-cpp; part of the io component).
#pragma once

#include <string>

#include "umbra/config.hpp"

namespace umbra {

// YAML with one commented line per parameter.
std::string config_to_yaml(const EngineConfig& c);
// A Markdown table of every parameter whose value differs between the paper
// and strict profiles: name, both values, meaning, where it takes effect.
std::string profiles_markdown();
// Reading starts from profile_config(`profile`), or from the profile the
// file's own `profile:` key names (it wins); the other keys override it.
// Throws InputError (file, line) for unknown keys, profiles or bad values.
EngineConfig config_from_yaml_file(const std::string& path, const std::string& profile = "paper");
// The same for YAML text; `name` is used in messages in place of a file path.
EngineConfig config_from_yaml_string(const std::string& yaml, const std::string& name,
                                     const std::string& profile = "paper");
// profile_config(), with an unknown name reported as InputError naming `path`.
EngineConfig profile_config_or_input_error(const std::string& profile, const std::string& path);

}  // namespace umbra
