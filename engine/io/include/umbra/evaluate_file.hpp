// The file side of umbra/evaluate.hpp: read a CommonRoad file, then evaluate
// it in every mode (part of the io component, which holds the reader).
#pragma once

#include <string>

#include "umbra/evaluate.hpp"

namespace umbra {

// Reads `file` (read_commonroad_file: its size limits and checks) and
// evaluates it; a file that cannot be read gives one refused row per mode
// with the reader's message (file, line, what is wrong). Never throws for bad
// input.
ScenarioEvaluation evaluate_scenario_file(const std::string& file, const EvaluationOptions& o);

}  // namespace umbra
