// Conversions between Python objects and umbra's types (convert.hpp).
#include "convert.hpp"

#include <pybind11/stl.h>

#include <stdexcept>

namespace umbra {
namespace py_binding {

std::vector<Vec2> points_of(const Array& a, const char* what) {
  if (a.ndim() != 2 || a.shape(1) != 2)
    throw std::invalid_argument(std::string(what) + " must be an N x 2 array of [x, y]");
  std::vector<Vec2> out;
  auto r = a.unchecked<2>();
  for (py::ssize_t i = 0; i < r.shape(0); ++i) out.emplace_back(r(i, 0), r(i, 1));
  return out;
}

Array points_array(const std::vector<Vec2>& pts) {
  Array a({static_cast<py::ssize_t>(pts.size()), py::ssize_t{2}});
  auto w = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < pts.size(); ++i) {
    w(static_cast<py::ssize_t>(i), 0) = pts[i].x();
    w(static_cast<py::ssize_t>(i), 1) = pts[i].y();
  }
  return a;
}

AgentType agent_type_from(const std::string& s) {
  for (AgentType t : {AgentType::Pedestrian, AgentType::Bicycle, AgentType::Car, AgentType::Truck, AgentType::Bus,
                      AgentType::Motorcycle})
    if (s == to_string(t)) return t;
  throw std::invalid_argument("unknown obstacle type '" + s + "' (pedestrian, bicycle, car, truck, bus or motorcycle)");
}

LaneletType lanelet_type_from(const std::string& s) {
  for (int k = 0; k <= static_cast<int>(LaneletType::Unknown); ++k) {
    const auto t = static_cast<LaneletType>(k);
    if (s == to_string(t)) return t;
  }
  throw std::invalid_argument("unknown lanelet type '" + s + "'");
}

py::dict observation_dict(const Observation& o) {
  py::dict d;
  d["slot"] = o.slot;
  d["id"] = o.id;
  d["type"] = to_string(o.type);
  d["static"] = o.is_static;
  d["building"] = o.is_building;
  d["visible"] = o.visible;
  d["x"] = o.position.x();
  d["y"] = o.position.y();
  d["heading"] = o.orientation_rad;
  d["velocity"] = o.velocity_mps;
  d["length"] = o.length_m;
  d["width"] = o.width_m;
  return d;
}

namespace {

// Rows [x, y, heading, length, width(, velocity)]: slot and id = row.
std::vector<Observation> observations_of_rows(const py::object& obj) {
  std::vector<Observation> out;
  const Array a = py::cast<Array>(obj);
  if (a.ndim() == 1 && a.shape(0) == 0) return out;
  if (a.ndim() != 2 || (a.shape(1) != 5 && a.shape(1) != 6))
    throw std::invalid_argument(
        "obstacles must be an N x 5 array [x, y, heading, length, width] (or N x 6 with velocity)");
  auto r = a.unchecked<2>();
  for (py::ssize_t i = 0; i < r.shape(0); ++i) {
    Observation o;
    o.slot = static_cast<int>(i);
    o.id = i;
    o.position = Vec2(r(i, 0), r(i, 1));
    o.orientation_rad = r(i, 2);
    o.length_m = r(i, 3);
    o.width_m = r(i, 4);
    o.velocity_mps = a.shape(1) == 6 ? r(i, 5) : 0.0;
    out.push_back(o);
  }
  return out;
}

// Obstacle `k` of a list of dicts.
Observation observation_of_dict(const py::dict& d, int k) {
  Observation o;
  auto get = [&](const char* key) {
    if (!d.contains(key))
      throw std::invalid_argument(std::string("obstacle ") + std::to_string(k) + ": no key '" + key + "'");
    return py::cast<double>(d[key]);
  };
  o.slot = d.contains("slot") ? py::cast<int>(d["slot"]) : k;
  o.id = d.contains("id") ? py::cast<Id>(d["id"]) : o.slot;
  o.position = Vec2(get("x"), get("y"));
  o.orientation_rad = get("heading");
  o.length_m = get("length");
  o.width_m = get("width");
  o.velocity_mps = d.contains("velocity") ? py::cast<double>(d["velocity"]) : 0.0;
  if (d.contains("type")) o.type = agent_type_from(py::cast<std::string>(d["type"]));
  if (d.contains("static")) o.is_static = py::cast<bool>(d["static"]);
  if (d.contains("building")) o.is_building = py::cast<bool>(d["building"]);
  return o;
}

}  // namespace

std::vector<Observation> observations_of(const py::object& obj) {
  if (obj.is_none()) return {};
  bool rows = py::isinstance<py::array>(obj);  // an array, or a sequence of rows (not dicts)
  if (!rows)
    for (const py::handle h : obj) rows = rows || !py::isinstance<py::dict>(h);
  if (rows) return observations_of_rows(obj);
  std::vector<Observation> out;
  int k = 0;
  for (const py::handle h : obj) out.push_back(observation_of_dict(py::cast<py::dict>(h), k++));
  return out;
}

EgoState ego_of(const py::sequence& s) {
  if (py::len(s) != 4) throw std::invalid_argument("ego must be [x, y, orientation, velocity]");
  EgoState e;
  e.position = Vec2(py::cast<double>(s[0]), py::cast<double>(s[1]));
  e.orientation_rad = py::cast<double>(s[2]);
  e.velocity_mps = py::cast<double>(s[3]);
  return e;
}

void fill_batch(const Array& t, TrajectoryBatch& b) {
  if (t.ndim() != 3 || t.shape(2) != 4)
    throw std::invalid_argument("trajectories must be an N x T x 4 array [x, y, orientation, velocity]");
  const int n = static_cast<int>(t.shape(0)), steps = static_cast<int>(t.shape(1));
  b.resize(n, steps);
  auto r = t.unchecked<3>();
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < steps; ++k) {
      const std::size_t j = static_cast<std::size_t>(i) * static_cast<std::size_t>(steps) + static_cast<std::size_t>(k);
      b.x[j] = r(i, k, 0);
      b.y[j] = r(i, k, 1);
      b.orientation_rad[j] = r(i, k, 2);
      b.velocity_mps[j] = r(i, k, 3);
    }
}

py::dict result_dict(const StepResult& r, const SafetyModule* safety) {
  py::dict d;
  d["step"] = r.step;
  d["visible_area_m2"] = r.visible_area_m2;
  d["occluded_area_m2"] = r.occluded_area_m2;
  d["occluded_area_all_m2"] = r.occluded_area_all_m2;
  d["memoryless_occluded_area_m2"] = r.memoryless_occluded_area_m2;
  d["visible_obstacles"] = r.visible_obstacles;
  d["sensor_inside"] = r.sensor_inside;  // obstacle index whose footprint holds the sensor (-1: none)
  d["step_us"] = r.step_us;
  d["phantoms"] = safety ? safety->phantom_count() : 0;
  d["tracked"] = safety ? safety->tracked_count() : 0;
  return d;
}

}  // namespace py_binding
}  // namespace umbra
