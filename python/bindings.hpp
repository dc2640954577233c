// The parts of the `umbra` Python module, one function a bound class (or a
// few small related ones), called in this order by PYBIND11_MODULE in
// umbra_module.cpp (types before the functions whose signatures name them).
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "umbra/scenario.hpp"

namespace umbra {
namespace py_binding {

void bind_scenario(pybind11::module_& m);  // Scenario, read_commonroad (bind_scenario.cpp)
void bind_network(pybind11::module_& m);   // RoadNetwork (bind_road.cpp)
void bind_route(pybind11::module_& m);     // Route, plan_route (bind_road.cpp)
void bind_config(pybind11::module_& m);    // SafetyConfig, EngineConfig (bind_config.cpp)
void bind_engine(pybind11::module_& m);    // Engine (bind_engine.cpp)
void bind_replay(pybind11::module_& m);    // Replay (bind_replay.cpp)
void bind_static(pybind11::module_& m);    // occupancy grids, point clouds (bind_static.cpp)
void bind_evaluate(pybind11::module_& m);  // evaluate_scenario, evaluation_files (bind_evaluate.cpp)

// For Engine (bind_static.cpp): static segments from an (N, 2, 2) array (or
// a list of ((x0, y0), (x1, y1))); an int8 grid's cells, width and height,
// checked (rows x columns, row 0 the bottom); (x, y) from a sequence.
std::vector<std::array<Vec2, 2>> segments_of(
    const pybind11::array_t<double, pybind11::array::c_style | pybind11::array::forcecast>& a);
struct GridCells {
  std::span<const std::int8_t> cells;
  int width = 0, height = 0;
};
GridCells grid_cells_of(const pybind11::array_t<std::int8_t, pybind11::array::c_style | pybind11::array::forcecast>& a);
Vec2 vec2_of(const pybind11::sequence& s, const char* what);

}  // namespace py_binding
}  // namespace umbra
