// umbra.Scenario (a CommonRoad scenario or Lanelet2 map), umbra.read_commonroad and umbra.read_lanelet2.
#include <pybind11/stl.h>

#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "bindings.hpp"
#include "convert.hpp"
#include "umbra/commonroad.hpp"
#include "umbra/error.hpp"
#include "umbra/geometry.hpp"
#include "umbra/lanelet2.hpp"
#include "umbra/obstacle_csv.hpp"
#include "umbra/replay.hpp"

namespace umbra {
namespace py_binding {
namespace {

py::tuple initial_state(const Scenario& s) {
  if (s.planning_problems.empty()) throw InputError(s.file, 0, "no planning problem");
  const State& st = s.planning_problems.front().initial_state;
  if (!st.position) throw InputError(s.file, st.line, "the initial state has no position");
  return py::make_tuple(st.position->x(), st.position->y(), st.orientation_rad ? st.orientation_rad->mid() : 0.0,
                        st.velocity_mps ? st.velocity_mps->mid() : 0.0);
}

// The obstacles with a pose at `step` and a box (obstacle_box(): shape
// offsets applied), as scenario_observations() gives them to the safety
// module; those without a pose or a box (an empty shape, a polygon without
// points) are left out.
py::list obstacles_at(const Scenario& s, int step) {
  std::vector<Observation> obs;
  scenario_observations(s, step, {}, obs);
  py::list out;
  for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
    const Obstacle& o = s.obstacles[i];
    if (o.pose_at(step) && obstacle_box(o.shape, Vec2::Zero(), 0.0)) out.append(observation_dict(obs[i]));
  }
  return out;
}

// read_lanelet2: the projection by name, the segments as ((x0, y0), (x1, y1)).
py::tuple read_lanelet2(const std::string& path, std::optional<std::pair<double, double>> origin,
                        const std::string& projection) {
  Lanelet2Options opt;
  opt.origin_latlon_deg = origin;
  if (projection == "local") opt.projection = Lanelet2Options::Projection::Local;
  else if (projection == "utm") opt.projection = Lanelet2Options::Projection::Utm;
  else if (projection != "auto")
    throw std::invalid_argument("projection must be 'auto', 'local' or 'utm', got '" + projection + "'");
  Lanelet2Map m = read_lanelet2_file(path, opt);
  py::list segments;
  for (const auto& s : m.occluder_segments)
    segments.append(py::make_tuple(py::make_tuple(s[0].x(), s[0].y()), py::make_tuple(s[1].x(), s[1].y())));
  return py::make_tuple(std::make_shared<Scenario>(std::move(m.scenario)), segments);
}

}  // namespace

void bind_scenario(py::module_& m) {
  py::class_<Scenario, std::shared_ptr<Scenario>>(
      m, "Scenario",
      "A CommonRoad scenario as read by read_commonroad(): lanelets, obstacles and planning problems. "
      "RoadNetwork(scenario) builds its road network; obstacles_at(step) gives its obstacles for Engine.step.")
      .def_readonly("file", &Scenario::file, "The path it was read from (str)")
      .def_readonly("version", &Scenario::version, "The CommonRoad format version: '2020a', '2018b', ...")
      .def_readonly("benchmark_id", &Scenario::benchmark_id, "The scenario's benchmark id (str)")
      .def_readonly("dt", &Scenario::dt_s, "Time step size in seconds")
      .def_readonly("warnings", &Scenario::warnings,
                    "What a lenient read accepted with a warning: list of 'FILE:LINE: what'")
      .def_property_readonly(
          "lanelet_count", [](const Scenario& s) { return s.lanelets.size(); }, "Number of lanelets")
      .def_property_readonly(
          "obstacle_count", [](const Scenario& s) { return s.obstacles.size(); },
          "Number of obstacles (static and dynamic); a good max_obstacles for Engine")
      .def_property_readonly(
          "planning_problem_count", [](const Scenario& s) { return s.planning_problems.size(); },
          "Number of planning problems")
      .def("last_step", &Scenario::last_step,
           "The last time step at which anything happens (obstacle trajectories, occupancy sets, goal time "
           "intervals); 0 if nothing moves")
      .def("initial_state", &initial_state,
           "The first planning problem's initial state as a tuple (x, y, orientation, velocity); raises InputError "
           "without a planning problem")
      .def(
          "with_obstacles",
          [](const Scenario& s, const std::string& csv_path) {
            auto out = std::make_shared<Scenario>(s);
            add_obstacles(*out, read_obstacle_csv(csv_path, out->warnings), csv_path);
            return out;
          },
          py::arg("csv_path"),
          "A copy with the obstacles of an object-list CSV added (step,id,type,x,y,orientation,length,width,velocity; "
          "docs/inputs.md, 'Object lists'); raises InputError 'FILE:LINE: what' for an unusable file or an id the "
          "scenario already uses")
      .def("obstacles_at", &obstacles_at, py::arg("step"),
           "Obstacles with a pose at time step `step` as dicts for Engine.step (slot = obstacle index; the first "
           "shape primitive as a box, shape offsets applied; keys of Engine.observations())");

  m.def(
      "read_commonroad", [](const std::string& path) { return std::make_shared<Scenario>(read_commonroad_file(path)); },
      py::arg("path"),
      "Read a CommonRoad XML file (2020a or 2018b) into a Scenario; raises InputError 'FILE:LINE: what' for a file "
      "it cannot use");
  m.def("read_lanelet2", &read_lanelet2, py::arg("path"), py::arg("origin") = py::none(),
        py::arg("projection") = "auto",
        "Read a Lanelet2 map (.osm) into (Scenario, occluder segments): lanelets only, segments of buildings, "
        "walls and fences as ((x0, y0), (x1, y1)) in metres. origin: (lat, lon) in degrees for lat/lon maps "
        "(default: the first node); projection: 'auto' (local_x/local_y when every lanelet node has them), "
        "'local' (transverse Mercator around the origin) or 'utm'. Raises InputError 'FILE:LINE: what' "
        "(docs/inputs.md)");
}

}  // namespace py_binding
}  // namespace umbra
