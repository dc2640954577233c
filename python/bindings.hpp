// The parts of the `umbra` Python module, one function a bound class (or a
// few small related ones), called in this order by PYBIND11_MODULE in
// umbra_module.cpp (types before the functions whose signatures name them).
#pragma once

#include <pybind11/pybind11.h>

namespace umbra {
namespace py_binding {

void bind_scenario(pybind11::module_& m);  // Scenario, read_commonroad (bind_scenario.cpp)
void bind_network(pybind11::module_& m);   // RoadNetwork (bind_road.cpp)
void bind_route(pybind11::module_& m);     // Route, plan_route (bind_road.cpp)
void bind_config(pybind11::module_& m);    // SafetyConfig, EngineConfig (bind_config.cpp)
void bind_engine(pybind11::module_& m);    // Engine (bind_engine.cpp)
void bind_replay(pybind11::module_& m);    // Replay (bind_replay.cpp)

}  // namespace py_binding
}  // namespace umbra
