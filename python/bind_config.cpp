// umbra.SafetyConfig and umbra.EngineConfig (YAML through umbra_io).
#include <pybind11/stl.h>

#include <string>

#include "bindings.hpp"
#include "convert.hpp"
#include "umbra/config.hpp"
#include "umbra/config_yaml.hpp"

namespace umbra {
namespace py_binding {

namespace {

void bind_safety_config(py::module_& m) {
  py::class_<SafetyConfig>(m, "SafetyConfig",
                           "Safety parameters, EngineConfig.safety (the main ones; `umbra config` prints all, with "
                           "units; from_yaml/to_yaml of EngineConfig hold all)")
      .def_readwrite("max_pedestrians", &SafetyConfig::max_pedestrians, "At most this many pedestrian phantoms")
      .def_readwrite("max_vehicles", &SafetyConfig::max_vehicles,
                     "At most this many vehicle phantoms (cars, bicycles, trucks together)")
      .def_readwrite("max_tracked", &SafetyConfig::max_tracked, "At most this many obstacles tracked out of sight")
      .def_readwrite("drop_tracks_in_view", &SafetyConfig::drop_tracks_in_view,
                     "Drop a tracked obstacle once a sensor sees every place it could have reached (default False: "
                     "keep it track_timeout_s, as the reference)")
      .def_readwrite("track_reach_accel_mps2", &SafetyConfig::track_reach_accel_mps2,
                     "drop_tracks_in_view: the places an obstacle reached at its last speed plus this acceleration "
                     "(m/s2)")
      .def_readwrite("max_predictions_per_agent", &SafetyConfig::max_predictions_per_agent,
                     "At most this many predictions per agent (path x end-speed factor)")
      .def_readwrite("max_trajectories", &SafetyConfig::max_trajectories, "Budget of one Engine.assess call")
      .def_readwrite("horizon_s", &SafetyConfig::horizon_s, "Prediction horizon (s), at the engine's dt")
      .def_readwrite("r_max", &SafetyConfig::r_max, "A trajectory is rejected when its max risk exceeds this")
      .def_readwrite("harm_max", &SafetyConfig::harm_max,
                     "... or when the harm at a prediction's most probable step exceeds this")
      .def_readwrite("spawn_cars", &SafetyConfig::spawn_cars, "Spawn car phantoms")
      .def_readwrite("spawn_bicycles", &SafetyConfig::spawn_bicycles, "Spawn bicycle phantoms")
      .def_readwrite("spawn_trucks", &SafetyConfig::spawn_trucks, "Spawn truck phantoms")
      .def_readwrite("min_occluded_area_m2", &SafetyConfig::min_occluded_area_m2,
                     "Occluded regions smaller than this (m2) hold no phantom")
      .def_readwrite("harm_parties", &SafetyConfig::harm_parties,
                     "Whose harm counts: 'phantom' (the other party's, paper) or 'both' (strict)")
      .def_readwrite("vehicle_fit", &SafetyConfig::vehicle_fit,
                     "How a vehicle phantom fits a region: 'partial' (paper) or 'whole' (strict)")
      .def_readwrite("vehicle_order", &SafetyConfig::vehicle_order,
                     "Which spawn points are kept: 'nearest' the ego (paper) or the region's 'front' (strict)")
      .def_readwrite("phantoms_on_route", &SafetyConfig::phantoms_on_route,
                     "The ego's own route lanes hold vehicle phantoms too")
      .def_readwrite("pedestrians_on_walkable", &SafetyConfig::pedestrians_on_walkable,
                     "Pedestrian phantoms in the occluded cells of walkable lanelets (strict)")
      .def_readwrite("pedestrians_behind_buildings", &SafetyConfig::pedestrians_behind_buildings,
                     "Pedestrian phantoms behind buildings (strict)")
      .def_readwrite("pedestrians_behind_turns", &SafetyConfig::pedestrians_behind_turns,
                     "Pedestrian phantoms behind turns of the path")
      .def_readwrite("fallback", &SafetyConfig::fallback,
                     "When no trajectory passes: 'feasible' (paper) or 'collision_free' (strict)");
}

void bind_sensor_mount(py::module_& m) {
  py::class_<SensorMount>(m, "SensorMount",
                          "One sensor on the ego: mount offset in the ego frame (x forward, y left), yaw to the ego "
                          "heading, range and field of view")
      .def(py::init([](double x_m, double y_m, double yaw_rad, double range_m, double fov_deg) {
             return SensorMount{x_m, y_m, yaw_rad, range_m, fov_deg};
           }),
           py::arg("x_m") = 0.0, py::arg("y_m") = 0.0, py::arg("yaw_rad") = 0.0, py::arg("range_m") = 60.0,
           py::arg("fov_deg") = 360.0, "A mount; the engine checks it (InputError) when it is built")
      .def_readwrite("x_m", &SensorMount::x_m, "Mount offset forward of the ego position (m)")
      .def_readwrite("y_m", &SensorMount::y_m, "Mount offset to the left (m)")
      .def_readwrite("yaw_rad", &SensorMount::yaw_rad, "Mount heading relative to the ego heading (rad)")
      .def_readwrite("range_m", &SensorMount::range_m, "Disc radius (m), > 0")
      .def_readwrite("fov_deg", &SensorMount::fov_deg, "Field of view (deg) in (0, 360], centred on the mount heading")
      .def("__repr__", [](const SensorMount& s) {
        return "SensorMount(x_m=" + std::to_string(s.x_m) + ", y_m=" + std::to_string(s.y_m) +
               ", yaw_rad=" + std::to_string(s.yaw_rad) + ", range_m=" + std::to_string(s.range_m) +
               ", fov_deg=" + std::to_string(s.fov_deg) + ")";
      });
}

void bind_engine_config(py::module_& m) {
  py::class_<EngineConfig>(m, "EngineConfig",
                           "Engine parameters (the main ones as attributes); from_yaml/to_yaml hold every one")
      .def(py::init<>(), "The defaults: the paper profile")
      .def_static(
          "from_yaml",
          [](const std::string& p, const std::string& profile) { return config_from_yaml_file(p, profile); },
          py::arg("path"), py::arg("profile") = "paper",
          "Read a YAML file over the profile's defaults; raises InputError 'FILE:LINE: what'")
      .def_static(
          "from_yaml_string",
          [](const std::string& y, const std::string& profile) {
            return config_from_yaml_string(y, "<string>", profile);
          },
          py::arg("yaml"), py::arg("profile") = "paper", "The same from a YAML string")
      .def_static(
          "from_profile", [](const std::string& name) { return profile_config_or_input_error(name, "<profile>"); },
          py::arg("name"), "The defaults of a profile: paper (the reference's semantics) or strict")
      .def(
          "to_yaml", [](const EngineConfig& c) { return config_to_yaml(c); },
          "Every parameter as YAML with units (what `umbra config` prints)")
      .def_readwrite("resolution_m", &EngineConfig::resolution_m, "Lane grid cell size (m)")
      .def_readwrite("sensor_range_m", &EngineConfig::sensor_range_m, "Sensor disc radius (m)")
      .def_readwrite("sensor_fov_deg", &EngineConfig::sensor_fov_deg, "Field of view (deg), centred on the heading")
      .def_readwrite("sensors", &EngineConfig::sensors,
                     "Several sensors (list of SensorMount, at most 8, assigned whole: the getter returns a copy); "
                     "empty: one sensor at the ego position with sensor_range_m and sensor_fov_deg")
      .def_readwrite("bicycles_occlude", &EngineConfig::bicycles_occlude, "Bicycles cast shadows")
      .def_readwrite("tracking", &EngineConfig::tracking, "Occlusion tracking (False: occluded = not visible now)")
      .def_readwrite("update_every", &EngineConfig::update_every, "Tracking updates every K steps")
      .def_readwrite("max_cells", &EngineConfig::max_cells, "Cell budget: larger road networks are rejected")
      .def_readwrite("max_columns", &EngineConfig::max_columns, "Budget of the widest lane, in cells")
      .def_readwrite("threads", &EngineConfig::threads, "Worker threads (0: all cores)")
      .def_readwrite("profile", &EngineConfig::profile, "The profile the values started from: 'paper' or 'strict'")
      .def_readwrite("cadence_steps", &EngineConfig::cadence_steps, "The whole module runs every K steps")
      .def_readwrite("tracking_model", &EngineConfig::tracking_model,
                     "How hidden space grows: 'disc' (the paper's) or 'along_s'")
      .def_readwrite("inflow", &EngineConfig::inflow, "Road users may enter at map edges")
      .def_readwrite("reinit", &EngineConfig::reinit,
                     "Re-initialisation of emptied tracked sets: 'lanelet', 'global' or 'none'")
      .def_readwrite("min_area_m2", &EngineConfig::min_area_m2,
                     "Tracked occluded pieces of at most this area (m2) are dropped (0: none)")
      .def_readwrite("safety", &EngineConfig::safety, "The safety parameters (SafetyConfig), changed in place");
}

}  // namespace

void bind_config(py::module_& m) {
  bind_safety_config(m);
  bind_sensor_mount(m);
  bind_engine_config(m);
}

}  // namespace py_binding
}  // namespace umbra
