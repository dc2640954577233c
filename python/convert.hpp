// Conversions between Python objects and umbra's types, shared by the
// binding files of the `umbra` module (python/bind_*.cpp): NumPy point
// arrays, obstacle boxes (arrays or dicts), ego states, trajectory batches
// and the dicts the module returns.
//
// Errors: std::invalid_argument (pybind11 raises ValueError) with a message
// naming what is wrong.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>
#include <vector>

#include "umbra/occlusion_model.hpp"
#include "umbra/risk.hpp"
#include "umbra/safety.hpp"
#include "umbra/scenario.hpp"

namespace umbra {
namespace py_binding {

namespace py = pybind11;

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

// An N x 2 array of [x, y] as points; `what` names the argument in errors.
std::vector<Vec2> points_of(const Array& a, const char* what);
// Points as an N x 2 array.
Array points_array(const std::vector<Vec2>& pts);

// By name (to_string()): pedestrian, bicycle, car, truck, bus, motorcycle.
AgentType agent_type_from(const std::string& s);
LaneletType lanelet_type_from(const std::string& s);

// An obstacle box as a dict: slot, id, type, static, visible, x, y, heading,
// velocity, length, width.
py::dict observation_dict(const Observation& o);
// Obstacles: an N x 5 array (or list of rows) [x, y, heading, length, width]
// (optionally a 6th column, velocity), row i in slot i, type car, dynamic; or
// a list of dicts with keys x, y, heading, length, width and optional
// velocity, slot (default: the position in the list), id, type, static.
// None gives no obstacles.
std::vector<Observation> observations_of(const py::object& obj);
// [x, y, orientation, velocity].
EgoState ego_of(const py::sequence& s);
// An N x T x 4 array [x, y, orientation, velocity] into `b` (resized).
void fill_batch(const Array& t, TrajectoryBatch& b);

// A step's result as the dict Engine.step and Replay.step return; phantoms
// and tracked from `safety` (0 without one).
py::dict result_dict(const StepResult& r, const SafetyModule* safety);

}  // namespace py_binding
}  // namespace umbra
