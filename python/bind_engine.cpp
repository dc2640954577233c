// umbra.Engine: the embedding facade (umbra/engine.hpp) stepped with
// obstacle boxes; cells as arrays, phantoms with their predictions, risk of
// trajectory arrays.
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <optional>
#include <vector>

#include "bindings.hpp"
#include "convert.hpp"
#include "umbra/engine.hpp"

namespace umbra {
namespace py_binding {
namespace {

// The engine with the road network it reads kept alive, and scratch for
// cell queries.
struct PyEngine {
  std::shared_ptr<const RoadNetwork> net;
  std::unique_ptr<Engine> eng;
  std::vector<std::uint32_t> cells;
  int next_step = 0;
  std::optional<int> last_step;  // the time index of the last step() (None before the first)

  py::dict cell_arrays(Engine::Cells which) {
    eng->cells(which, cells);
    const GridOcclusion& g = eng->grid();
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

std::unique_ptr<PyEngine> make_engine(std::shared_ptr<RoadNetwork> net, const EngineConfig* cfg, double dt,
                                      std::size_t max_obstacles) {
  auto e = std::make_unique<PyEngine>();
  e->net = net;
  e->eng = std::make_unique<Engine>(*net, cfg ? *cfg : EngineConfig{}, dt, max_obstacles);
  e->cells.reserve(e->eng->grid().cell_count());
  return e;
}

py::dict engine_step(PyEngine& e, const py::sequence& ego, const py::object& obstacles, std::optional<int> step) {
  const std::vector<Observation> obs = observations_of(obstacles);
  const int t = step ? *step : e.next_step;
  e.next_step = t + 1;
  e.last_step = t;
  return result_dict(e.eng->step(t, ego_of(ego), obs), &e.eng->safety());
}

py::list engine_observations(const PyEngine& e) {
  py::list out;
  for (const Observation& o : e.eng->observations()) out.append(observation_dict(o));
  return out;
}

// An agent as a dict, its predictions a P x T x 5 array [x, y, heading,
// velocity, position variance] and their position covariances P x T x 2 x 2.
py::dict agent_dict(const Agent& a, const Predictions& p) {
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
  const auto np = static_cast<py::ssize_t>(a.predictions), nt = static_cast<py::ssize_t>(p.steps);
  Array pr({np, nt, py::ssize_t{5}}), cov({np, nt, py::ssize_t{2}, py::ssize_t{2}});
  auto w = pr.mutable_unchecked<3>();
  auto c = cov.mutable_unchecked<4>();
  for (int j = 0; j < a.predictions; ++j)
    for (int t = 0; t < p.steps; ++t) {
      const std::size_t k = static_cast<std::size_t>(a.first_prediction + j) * static_cast<std::size_t>(p.steps) +
                            static_cast<std::size_t>(t);
      w(j, t, 0) = p.x[k];
      w(j, t, 1) = p.y[k];
      w(j, t, 2) = std::atan2(p.sin_h[k], p.cos_h[k]);
      w(j, t, 3) = p.v[k];
      w(j, t, 4) = p.var_xx[k];
      c(j, t, 0, 0) = p.var_xx[k];
      c(j, t, 0, 1) = c(j, t, 1, 0) = p.var_xy[k];
      c(j, t, 1, 1) = p.var_yy[k];
    }
  d["predictions"] = pr;
  d["covariances"] = cov;
  return d;
}

py::list engine_phantoms(const PyEngine& e) {
  const Predictions& p = e.eng->predictions();
  py::list out;
  for (const Agent& a : e.eng->agents()) out.append(agent_dict(a, p));
  return out;
}

py::dict engine_assess(const PyEngine& e, const Array& traj) {
  TrajectoryBatch b;
  fill_batch(traj, b);
  std::vector<TrajectoryRisk> r(static_cast<std::size_t>(b.count));
  e.eng->assess(b, r);
  const auto n = static_cast<py::ssize_t>(r.size());
  Array risk(n), prob(n), harm(n);
  py::array_t<std::int32_t> agent(n), worst_step(n);
  py::array_t<bool> passes(n);
  for (py::ssize_t i = 0; i < n; ++i) {
    const TrajectoryRisk& x = r[static_cast<std::size_t>(i)];
    risk.mutable_at(i) = x.max_risk;
    prob.mutable_at(i) = x.max_probability;
    harm.mutable_at(i) = x.max_harm;
    agent.mutable_at(i) = x.worst_agent;
    worst_step.mutable_at(i) = x.worst_step;
    passes.mutable_at(i) = x.passes;
  }
  py::dict d;
  d["max_risk"] = risk;
  d["max_probability"] = prob;
  d["max_harm"] = harm;
  d["worst_agent"] = agent;
  d["worst_step"] = worst_step;
  d["passes"] = passes;
  if (n > 0) {
    const Selection s = e.eng->select(b, r);
    d["selected"] = s.index;
    d["fallback"] = s.fallback;
  }
  return d;
}

}  // namespace

void bind_engine(py::module_& m) {
  py::class_<PyEngine>(m, "Engine",
                       "The grid engine and the safety assessment on one road network, stepped with obstacle boxes "
                       "you supply (the C++ umbra::Engine): visibility, tracked occlusion, phantoms and their "
                       "predictions, risk of candidate trajectories")
      .def(py::init(&make_engine), py::arg("network"), py::arg("config") = nullptr, py::arg("dt") = 0.1,
           py::arg("max_obstacles") = 64,
           "network: a RoadNetwork (kept alive by the engine); config: an EngineConfig (default: the paper "
           "profile); dt: the time step (s); max_obstacles: obstacles per step at most (their slots lie below it). "
           "Raises InputError for a configuration out of range or beyond the cell budgets")
      .def(
          "set_reference", [](PyEngine& e, const Route& r) { e.eng->set_reference(r); }, py::arg("route"),
          "Reference path for phantoms: a Route")
      .def(
          "set_reference",
          [](PyEngine& e, const Array& points, const std::vector<int>& lanes) {
            e.eng->set_reference(CurvilinearFrame(points_of(points, "points")), lanes);
          },
          py::arg("points"), py::arg("lanes") = std::vector<int>{},
          "Reference path as an N x 2 array, and its lane indices")
      .def(
          "set_static_segments",
          [](PyEngine& e, const Array& segments) { e.eng->set_static_segments(segments_of(segments)); },
          py::arg("segments"),
          "Static occluders: an (N, 2, 2) array of world segments [[x0, y0], [x1, y1]] (or a list of them), e.g. "
          "from occupancy_grid_file_segments or point_cloud_file_segments; replaces those given before, keeps the "
          "occupancy grid's. Allocates: call when the map changes, not per step")
      .def(
          "set_occupancy_grid",
          [](PyEngine& e, const py::array_t<std::int8_t, py::array::c_style | py::array::forcecast>& cells,
             double resolution, const py::sequence& origin, double yaw, int threshold) {
            const GridCells g = grid_cells_of(cells);
            e.eng->set_occupancy_grid(g.cells, g.width, g.height, resolution, vec2_of(origin, "origin"), yaw,
                                      threshold);
          },
          py::arg("cells"), py::arg("resolution"), py::arg("origin") = py::make_tuple(0.0, 0.0), py::arg("yaw") = 0.0,
          py::arg("threshold") = 65,
          "A live occupancy grid: int8 rows x columns in nav_msgs/OccupancyGrid order (row 0 the BOTTOM; 0..100, -1 "
          "unknown, counted free; occupied when >= threshold), resolution (m), origin (x, y) of its lower-left "
          "corner, yaw (rad). Its boundary replaces the previous grid's; set_static_segments' stay. O(cells), "
          "allocates: at a map update's rate, not per step")
      .def_property_readonly(
          "static_segment_count", [](const PyEngine& e) { return e.eng->static_segment_count(); },
          "Static occluder segments in force (set_static_segments + the occupancy grid's)")
      .def("step", &engine_step, py::arg("ego"), py::arg("obstacles") = py::none(), py::arg("step") = py::none(),
           "One step: ego [x, y, orientation, velocity]; obstacles an N x 5 array [x, y, heading, length, width] "
           "(N x 6 with velocity) or a list of dicts (x, y, heading, length, width; optional velocity, slot, id, "
           "type, static, building); step: time index (default: the previous one + 1, from 0). Returns a dict: "
           "step, visible_area_m2, occluded_area_m2, occluded_area_all_m2, memoryless_occluded_area_m2, "
           "visible_obstacles, sensor_inside, step_us, phantoms, tracked")
      .def(
          "visible_cells", [](PyEngine& e) { return e.cell_arrays(Engine::Cells::Visible); },
          "Cells seen in the last step: dict of arrays x, y (world, m), area, weight (m2), lane")
      .def(
          "occluded_cells", [](PyEngine& e) { return e.cell_arrays(Engine::Cells::Occluded); },
          "Tracked occluded cells after the last step (whole road), same arrays")
      .def("observations", &engine_observations,
           "The last step's obstacles as dicts (slot, id, type, static, building, visible, x, y, heading, velocity, "
           "length, width)")
      .def("phantoms", &engine_phantoms,
           "Agents of the last step (phantoms and obstacles out of sight): dicts with id, type, phantom, x, y, "
           "heading, velocity, length, width, lane, time_to_path_s, unseen_s, 'predictions' (P x T x 5 "
           "[x, y, heading, velocity, position variance], step k at k * dt after the step) and 'covariances' "
           "(P x T x 2 x 2 position covariances)")
      .def_property_readonly(
          "horizon_steps", [](const PyEngine& e) { return e.eng->safety().horizon_steps(); },
          "Steps T of every prediction (the horizon at dt, step 0 = now)")
      .def_property_readonly(
          "cell_count", [](const PyEngine& e) { return e.eng->grid().cell_count(); }, "Cells of the lane grids")
      .def_property_readonly(
          "road_area_m2", [](const PyEngine& e) { return e.eng->grid().road_area_m2(); },
          "Road area (m2), overlapping lanelets counted once")
      .def_property_readonly(
          "dt", [](const PyEngine& e) { return e.eng->dt_s(); }, "The time step (s)")
      .def_property_readonly(
          "max_obstacles", [](const PyEngine& e) { return e.eng->max_obstacles(); }, "Obstacles per step at most")
      .def_property_readonly(
          "last_step", [](const PyEngine& e) { return e.last_step; },
          "The time index of the last step (None before the first)")
      .def("assess", &engine_assess, py::arg("trajectories"),
           "Risk of N x T x 4 trajectories [x, y, orientation, velocity] (step 0 = now, at dt) against the last "
           "step's predictions: dict of arrays per trajectory (max_risk, max_probability, max_harm, worst_agent, "
           "worst_step, passes), and 'selected' (the first that passes, taking the batch as cost-sorted) with "
           "'fallback'");
}

}  // namespace py_binding
}  // namespace umbra
