// Python module `umbra` (pybind11, NumPy): CommonRoad files, road networks,
// the embedding Engine (umbra/engine.hpp), cells as arrays, phantoms and
// their predictions, risk of trajectory arrays. docs/api.md documents it.
//
// Errors: umbra::InputError becomes umbra.InputError (a ValueError) with the
// same message; std::invalid_argument and std::length_error become
// ValueError, std::out_of_range IndexError (pybind11's translation).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <string>
#include <vector>

#include "umbra/commonroad.hpp"
#include "umbra/config.hpp"
#include "umbra/engine.hpp"
#include "umbra/error.hpp"
#include "umbra/road_network.hpp"

namespace py = pybind11;
using namespace umbra;

namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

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
  throw std::invalid_argument("unknown obstacle type '" + s +
                              "' (pedestrian, bicycle, car, truck, bus or motorcycle)");
}

LaneletType lanelet_type_from(const std::string& s) {
  for (int k = 0; k <= static_cast<int>(LaneletType::Unknown); ++k) {
    const auto t = static_cast<LaneletType>(k);
    if (s == to_string(t)) return t;
  }
  throw std::invalid_argument("unknown lanelet type '" + s + "'");
}

// One obstacle box of a scenario at a step: the first primitive's box
// (circles: the square around them, polygons: their axis-aligned bounding box).
bool scenario_box(const Obstacle& o, int step, Observation& ob) {
  const auto pose = o.pose_at(step);
  if (!pose || o.shape.empty()) return false;
  const ShapePrimitive& p = o.shape.front();
  const double c = std::cos(pose->orientation_rad), s = std::sin(pose->orientation_rad);
  Vec2 centre = p.center;
  double heading = pose->orientation_rad, length = 0, width = 0;
  switch (p.kind) {
    case ShapePrimitive::Kind::Rectangle:
      length = p.length_m;
      width = p.width_m;
      heading += p.orientation_rad;
      break;
    case ShapePrimitive::Kind::Circle:
      length = width = 2 * p.radius_m;
      break;
    case ShapePrimitive::Kind::Polygon: {
      if (p.points.empty()) return false;
      Vec2 lo = p.points.front(), hi = lo;
      for (const Vec2& q : p.points) {
        lo = lo.cwiseMin(q);
        hi = hi.cwiseMax(q);
      }
      centre = 0.5 * (lo + hi);
      length = hi.x() - lo.x();
      width = hi.y() - lo.y();
      break;
    }
  }
  ob.position = pose->position + Vec2(c * centre.x() - s * centre.y(), s * centre.x() + c * centre.y());
  ob.orientation_rad = heading;
  ob.velocity_mps = pose->velocity_mps;
  ob.length_m = length;
  ob.width_m = width;
  ob.id = o.id;
  ob.type = agent_type_of(o.type);
  ob.is_static = o.role != ObstacleRole::Dynamic;
  return true;
}

py::dict observation_dict(const Observation& o) {
  py::dict d;
  d["slot"] = o.slot;
  d["id"] = o.id;
  d["type"] = to_string(o.type);
  d["static"] = o.is_static;
  d["visible"] = o.visible;
  d["x"] = o.position.x();
  d["y"] = o.position.y();
  d["heading"] = o.orientation_rad;
  d["velocity"] = o.velocity_mps;
  d["length"] = o.length_m;
  d["width"] = o.width_m;
  return d;
}

// Obstacles: an N x 5 array (or list of rows) [x, y, heading, length, width]
// (optionally a 6th column, velocity), row i in slot i, type car, dynamic; or a list of dicts
// with keys x, y, heading, length, width and optional velocity, slot (default:
// the position in the list), id, type, static.
std::vector<Observation> observations_of(const py::object& obj) {
  std::vector<Observation> out;
  if (obj.is_none()) return out;
  bool rows = py::isinstance<py::array>(obj);  // an array, or a sequence of rows (not dicts)
  if (!rows)
    for (const py::handle h : obj) rows = rows || !py::isinstance<py::dict>(h);
  if (rows) {
    const Array a = py::cast<Array>(obj);
    if (a.ndim() == 1 && a.shape(0) == 0) return out;
    if (a.ndim() != 2 || (a.shape(1) != 5 && a.shape(1) != 6))
      throw std::invalid_argument("obstacles must be an N x 5 array [x, y, heading, length, width] (or N x 6 with velocity)");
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
  int k = 0;
  for (const py::handle h : obj) {
    const py::dict d = py::cast<py::dict>(h);
    Observation o;
    auto get = [&](const char* key) {
      if (!d.contains(key)) throw std::invalid_argument(std::string("obstacle ") + std::to_string(k) + ": no key '" + key + "'");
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
    out.push_back(o);
    ++k;
  }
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

// The engine with the road network it reads kept alive, and scratch for
// cell queries.
struct PyEngine {
  std::shared_ptr<const RoadNetwork> net;
  std::unique_ptr<Engine> eng;
  std::vector<std::uint32_t> cells;
  int next_step = 0;

  py::dict cell_arrays(Engine::Cells which) {
    eng->cells(which, cells);
    const GridEngine& g = eng->grid();
    const auto n = static_cast<py::ssize_t>(cells.size());
    Array x(n), y(n), area(n), weight(n);
    py::array_t<std::int32_t> lane(n);
    auto wx = x.mutable_unchecked<1>(), wy = y.mutable_unchecked<1>(), wa = area.mutable_unchecked<1>(),
         ww = weight.mutable_unchecked<1>();
    auto wl = lane.mutable_unchecked<1>();
    const Vec2 o = g.origin();
    std::size_t gi = 0;
    const auto& grids = g.grids();
    for (py::ssize_t k = 0; k < n; ++k) {
      const std::size_t c = cells[static_cast<std::size_t>(k)];
      while (c >= grids[gi].cell0 + grids[gi].cells()) ++gi;  // cells come in grid order
      wx(k) = static_cast<double>(g.cell_x()[c]) + o.x();
      wy(k) = static_cast<double>(g.cell_y()[c]) + o.y();
      wa(k) = g.cell_area()[c];
      ww(k) = g.cell_weight()[c];
      wl(k) = grids[gi].lane;
    }
    py::dict d;
    d["x"] = x;
    d["y"] = y;
    d["area"] = area;
    d["weight"] = weight;
    d["lane"] = lane;
    return d;
  }
};

py::dict result_dict(const StepResult& r, const Engine& e) {
  py::dict d;
  d["step"] = r.step;
  d["visible_area_m2"] = r.visible_area_m2;
  d["occluded_area_m2"] = r.occluded_area_m2;
  d["occluded_area_all_m2"] = r.occluded_area_all_m2;
  d["memoryless_occluded_area_m2"] = r.memoryless_occluded_area_m2;
  d["visible_obstacles"] = r.visible_obstacles;
  d["step_us"] = r.step_us;
  d["phantoms"] = e.safety().phantom_count();
  d["tracked"] = e.safety().tracked_count();
  return d;
}

}  // namespace

PYBIND11_MODULE(umbra, m) {
  m.doc() = "umbra: occlusion-aware visibility, occlusion tracking, phantoms and risk (docs/api.md)";
  py::register_exception<InputError>(m, "InputError", PyExc_ValueError);

  py::class_<Scenario, std::shared_ptr<Scenario>>(m, "Scenario", "A CommonRoad scenario (read_commonroad)")
      .def_readonly("file", &Scenario::file)
      .def_readonly("version", &Scenario::version)
      .def_readonly("benchmark_id", &Scenario::benchmark_id)
      .def_readonly("dt", &Scenario::dt_s)
      .def_readonly("warnings", &Scenario::warnings)
      .def_property_readonly("lanelet_count", [](const Scenario& s) { return s.lanelets.size(); })
      .def_property_readonly("obstacle_count", [](const Scenario& s) { return s.obstacles.size(); })
      .def_property_readonly("planning_problem_count", [](const Scenario& s) { return s.planning_problems.size(); })
      .def("last_step", &Scenario::last_step)
      .def(
          "initial_state",
          [](const Scenario& s) {
            if (s.planning_problems.empty()) throw InputError(s.file, 0, "no planning problem");
            const State& st = s.planning_problems.front().initial_state;
            if (!st.position) throw InputError(s.file, st.line, "the initial state has no position");
            return py::make_tuple(st.position->x(), st.position->y(), st.orientation_rad ? st.orientation_rad->mid() : 0.0,
                                  st.velocity_mps ? st.velocity_mps->mid() : 0.0);
          },
          "The first planning problem's initial state (x, y, orientation, velocity)")
      .def(
          "obstacles_at",
          [](const Scenario& s, int step) {
            py::list out;
            for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
              Observation o;
              o.slot = static_cast<int>(i);
              if (scenario_box(s.obstacles[i], step, o)) out.append(observation_dict(o));
            }
            return out;
          },
          py::arg("step"),
          "Obstacles with a pose at the step as dicts for Engine.step (slot = obstacle index; the first shape "
          "primitive as a box)");

  m.def("read_commonroad", [](const std::string& path) { return std::make_shared<Scenario>(read_commonroad_file(path)); },
        py::arg("path"), "Read a CommonRoad XML file (2020a or 2018b); raises InputError 'FILE:LINE: what'");

  py::class_<RoadNetwork, std::shared_ptr<RoadNetwork>>(m, "RoadNetwork")
      .def(py::init([](const Scenario& s) { return std::make_shared<RoadNetwork>(s); }), py::arg("scenario"))
      .def_static(
          "from_lanelets",
          [](const py::list& lanelets) {
            std::vector<Lanelet> ls;
            for (const py::handle h : lanelets) {
              const py::dict d = py::cast<py::dict>(h);
              Lanelet l;
              l.id = py::cast<Id>(d["id"]);
              l.left_bound = points_of(py::cast<Array>(d["left"]), "left");
              l.right_bound = points_of(py::cast<Array>(d["right"]), "right");
              if (d.contains("successors")) l.successors = py::cast<std::vector<Id>>(d["successors"]);
              if (d.contains("predecessors")) l.predecessors = py::cast<std::vector<Id>>(d["predecessors"]);
              l.types.push_back(lanelet_type_from(d.contains("type") ? py::cast<std::string>(d["type"]) : "urban"));
              ls.push_back(std::move(l));
            }
            return std::make_shared<RoadNetwork>(road_network_from_lanelets(std::move(ls)));
          },
          py::arg("lanelets"),
          "From dicts {id, left: N x 2, right: N x 2, successors=[], predecessors=[], type='urban'}")
      .def_property_readonly("size", &RoadNetwork::size)
      .def_property_readonly("warnings", &RoadNetwork::warnings)
      .def("lane_ids", [](const RoadNetwork& n) {
        std::vector<Id> ids;
        for (const Lane& l : n.lanes()) ids.push_back(l.id);
        return ids;
      })
      .def("lane_polygon", [](const RoadNetwork& n, int index) {
        if (index < 0 || static_cast<std::size_t>(index) >= n.size()) throw py::index_error("lane index out of range");
        return points_array(n.lane(index).polygon);
      }, py::arg("index"), "Outline of lane `index` (left bound, then right bound reversed), N x 2");

  py::class_<Route>(m, "Route", "A planned route: lane indices and the smooth reference path")
      .def_readonly("lanes", &Route::lanes)
      .def_readonly("reaches_goal", &Route::reaches_goal)
      .def_property_readonly("length", [](const Route& r) { return r.reference.length(); })
      .def_property_readonly("points", [](const Route& r) { return points_array(r.reference.vertices()); })
      .def(
          "pose",
          [](const Route& r, double s) {
            const Vec2 p = r.reference.point(s);
            return py::make_tuple(p.x(), p.y(), r.reference.heading(s));
          },
          py::arg("s"), "(x, y, heading) at arc length s")
      .def(
          "project",
          [](const Route& r, double x, double y) -> py::object {
            const auto f = r.reference.project(Vec2(x, y));
            if (!f) return py::none();
            return py::make_tuple(f->s, f->d);
          },
          py::arg("x"), py::arg("y"), "(s, d) of a point, or None");
  m.def(
      "plan_route",
      [](const RoadNetwork& net, const Scenario& s) {
        if (s.planning_problems.empty()) throw InputError(s.file, 0, "no planning problem");
        return plan_route(net, s.planning_problems.front(), s.file);
      },
      py::arg("network"), py::arg("scenario"), "Route of the scenario's first planning problem");

  py::class_<SafetyConfig>(m, "SafetyConfig", "Safety parameters (see `umbra config` for all, with units)")
      .def_readwrite("max_pedestrians", &SafetyConfig::max_pedestrians)
      .def_readwrite("max_vehicles", &SafetyConfig::max_vehicles)
      .def_readwrite("max_tracked", &SafetyConfig::max_tracked)
      .def_readwrite("max_predictions_per_agent", &SafetyConfig::max_predictions_per_agent)
      .def_readwrite("max_trajectories", &SafetyConfig::max_trajectories)
      .def_readwrite("horizon_s", &SafetyConfig::horizon_s)
      .def_readwrite("r_max", &SafetyConfig::r_max)
      .def_readwrite("harm_max", &SafetyConfig::harm_max)
      .def_readwrite("spawn_cars", &SafetyConfig::spawn_cars)
      .def_readwrite("spawn_bicycles", &SafetyConfig::spawn_bicycles)
      .def_readwrite("spawn_trucks", &SafetyConfig::spawn_trucks)
      .def_readwrite("min_occluded_area_m2", &SafetyConfig::min_occluded_area_m2);
  py::class_<EngineConfig>(m, "EngineConfig", "Engine parameters; from_yaml/to_yaml hold every one")
      .def(py::init<>())
      .def_static("from_yaml", &config_from_yaml_file, py::arg("path"))
      .def_static("from_yaml_string", [](const std::string& y) { return config_from_yaml_string(y, "<string>"); },
                  py::arg("yaml"))
      .def("to_yaml", [](const EngineConfig& c) { return config_to_yaml(c); })
      .def_readwrite("resolution_m", &EngineConfig::resolution_m)
      .def_readwrite("sensor_range_m", &EngineConfig::sensor_range_m)
      .def_readwrite("sensor_fov_deg", &EngineConfig::sensor_fov_deg)
      .def_readwrite("bicycles_occlude", &EngineConfig::bicycles_occlude)
      .def_readwrite("tracking", &EngineConfig::tracking)
      .def_readwrite("update_every", &EngineConfig::update_every)
      .def_readwrite("max_cells", &EngineConfig::max_cells)
      .def_readwrite("max_columns", &EngineConfig::max_columns)
      .def_readwrite("threads", &EngineConfig::threads)
      .def_readwrite("safety", &EngineConfig::safety);

  py::class_<PyEngine>(m, "Engine", "The grid engine and the safety assessment, stepped with obstacle boxes")
      .def(py::init([](std::shared_ptr<RoadNetwork> net, const EngineConfig* cfg, double dt, std::size_t max_obstacles) {
             auto e = std::make_unique<PyEngine>();
             e->net = net;
             e->eng = std::make_unique<Engine>(*net, cfg ? *cfg : EngineConfig{}, dt, max_obstacles);
             e->cells.reserve(e->eng->grid().cell_count());
             return e;
           }),
           py::arg("network"), py::arg("config") = nullptr, py::arg("dt") = 0.1, py::arg("max_obstacles") = 64)
      .def(
          "set_reference", [](PyEngine& e, const Route& r) { e.eng->set_reference(r); }, py::arg("route"),
          "Reference path for phantoms: a Route")
      .def(
          "set_reference",
          [](PyEngine& e, const Array& points, const std::vector<int>& lanes) {
            e.eng->set_reference(CurvilinearFrame(points_of(points, "points")), lanes);
          },
          py::arg("points"), py::arg("lanes") = std::vector<int>{}, "Reference path as an N x 2 array, and its lane indices")
      .def(
          "step",
          [](PyEngine& e, const py::sequence& ego, const py::object& obstacles, std::optional<int> step) {
            const std::vector<Observation> obs = observations_of(obstacles);
            const int t = step ? *step : e.next_step;
            e.next_step = t + 1;
            return result_dict(e.eng->step(t, ego_of(ego), obs), *e.eng);
          },
          py::arg("ego"), py::arg("obstacles") = py::none(), py::arg("step") = py::none(),
          "One step: ego [x, y, orientation, velocity]; obstacles an N x 5 array [x, y, heading, length, width] "
          "(N x 6 with velocity) or a list of dicts; step: time index (default: the previous one + 1, from 0)")
      .def("visible_cells", [](PyEngine& e) { return e.cell_arrays(Engine::Cells::Visible); },
           "Cells seen in the last step: dict of arrays x, y (world, m), area, weight (m2), lane")
      .def("occluded_cells", [](PyEngine& e) { return e.cell_arrays(Engine::Cells::Occluded); },
           "Tracked occluded cells after the last step (whole road), same arrays")
      .def("observations", [](const PyEngine& e) {
        py::list out;
        for (const Observation& o : e.eng->observations()) out.append(observation_dict(o));
        return out;
      }, "The last step's obstacles, with 'visible'")
      .def(
          "phantoms",
          [](const PyEngine& e) {
            const Predictions& p = e.eng->predictions();
            py::list out;
            for (const Agent& a : e.eng->agents()) {
              py::dict d;
              d["id"] = a.id;
              d["type"] = to_string(a.type);
              d["phantom"] = a.phantom;
              d["x"] = a.position.x();
              d["y"] = a.position.y();
              d["heading"] = a.orientation_rad;
              d["velocity"] = a.velocity_mps;
              d["length"] = a.length_m;
              d["width"] = a.width_m;
              d["lane"] = a.lane;
              d["time_to_path_s"] = a.time_to_path_s;
              d["unseen_s"] = a.unseen_s;
              Array pr({static_cast<py::ssize_t>(a.predictions), static_cast<py::ssize_t>(p.steps), py::ssize_t{5}});
              auto w = pr.mutable_unchecked<3>();
              for (int j = 0; j < a.predictions; ++j)
                for (int t = 0; t < p.steps; ++t) {
                  const std::size_t k = static_cast<std::size_t>(a.first_prediction + j) * static_cast<std::size_t>(p.steps) +
                                        static_cast<std::size_t>(t);
                  w(j, t, 0) = p.x[k];
                  w(j, t, 1) = p.y[k];
                  w(j, t, 2) = std::atan2(p.sin_h[k], p.cos_h[k]);
                  w(j, t, 3) = p.v[k];
                  w(j, t, 4) = p.var_xx[k];
                }
              d["predictions"] = pr;
              out.append(d);
            }
            return out;
          },
          "Agents of the last step (phantoms and obstacles out of sight): dicts with 'predictions', a "
          "P x T x 5 array [x, y, heading, velocity, position variance]")
      .def_property_readonly("horizon_steps", [](const PyEngine& e) { return e.eng->safety().horizon_steps(); })
      .def_property_readonly("cell_count", [](const PyEngine& e) { return e.eng->grid().cell_count(); })
      .def_property_readonly("road_area_m2", [](const PyEngine& e) { return e.eng->grid().road_area_m2(); })
      .def(
          "assess",
          [](const PyEngine& e, const Array& traj) {
            TrajectoryBatch b;
            fill_batch(traj, b);
            std::vector<TrajectoryRisk> r(static_cast<std::size_t>(b.count));
            e.eng->assess(b, r);
            const auto n = static_cast<py::ssize_t>(r.size());
            Array risk(n), prob(n), harm(n);
            py::array_t<std::int32_t> agent(n), step(n);
            py::array_t<bool> passes(n);
            for (py::ssize_t i = 0; i < n; ++i) {
              const TrajectoryRisk& x = r[static_cast<std::size_t>(i)];
              risk.mutable_at(i) = x.max_risk;
              prob.mutable_at(i) = x.max_probability;
              harm.mutable_at(i) = x.max_harm;
              agent.mutable_at(i) = x.worst_agent;
              step.mutable_at(i) = x.worst_step;
              passes.mutable_at(i) = x.passes;
            }
            py::dict d;
            d["max_risk"] = risk;
            d["max_probability"] = prob;
            d["max_harm"] = harm;
            d["worst_agent"] = agent;
            d["worst_step"] = step;
            d["passes"] = passes;
            if (n > 0) {
              const Selection s = e.eng->select(b, r);
              d["selected"] = s.index;
              d["fallback"] = s.fallback;
            }
            return d;
          },
          py::arg("trajectories"),
          "Risk of N x T x 4 trajectories [x, y, orientation, velocity] (step 0 = now, at dt) against the last "
          "step's predictions: dict of arrays per trajectory, and 'selected' (the first that passes, taking the "
          "batch as cost-sorted) with 'fallback'");
}
