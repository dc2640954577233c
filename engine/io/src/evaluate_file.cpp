#include "umbra/evaluate_file.hpp"

#include <exception>

#include "umbra/commonroad.hpp"

namespace umbra {

ScenarioEvaluation evaluate_scenario_file(const std::string& file, const EvaluationOptions& o) {
  Scenario sc;
  try {
    sc = read_commonroad_file(file);
  } catch (const std::exception& e) {  // InputError, a length limit, an allocation failure: refused
    return refused_scenario(file, e.what(), o);
  }
  return evaluate_scenario(sc, file, o);
}

}  // namespace umbra
