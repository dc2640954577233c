// umbra.SafetyConfig and umbra.EngineConfig (YAML through umbra_io).
#include <pybind11/stl.h>

#include <string>

#include "bindings.hpp"
#include "convert.hpp"
#include "umbra/config.hpp"
#include "umbra/config_yaml.hpp"

namespace umbra {
namespace py_binding {

void bind_config(py::module_& m) {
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
      .def_readwrite("min_occluded_area_m2", &SafetyConfig::min_occluded_area_m2)
      .def_readwrite("harm_parties", &SafetyConfig::harm_parties)
      .def_readwrite("vehicle_fit", &SafetyConfig::vehicle_fit)
      .def_readwrite("vehicle_order", &SafetyConfig::vehicle_order)
      .def_readwrite("phantoms_on_route", &SafetyConfig::phantoms_on_route)
      .def_readwrite("pedestrians_on_walkable", &SafetyConfig::pedestrians_on_walkable)
      .def_readwrite("pedestrians_behind_buildings", &SafetyConfig::pedestrians_behind_buildings)
      .def_readwrite("pedestrians_behind_turns", &SafetyConfig::pedestrians_behind_turns)
      .def_readwrite("fallback", &SafetyConfig::fallback);
  py::class_<EngineConfig>(m, "EngineConfig", "Engine parameters; from_yaml/to_yaml hold every one")
      .def(py::init<>())
      .def_static(
          "from_yaml",
          [](const std::string& p, const std::string& profile) { return config_from_yaml_file(p, profile); },
          py::arg("path"), py::arg("profile") = "paper")
      .def_static(
          "from_yaml_string",
          [](const std::string& y, const std::string& profile) {
            return config_from_yaml_string(y, "<string>", profile);
          },
          py::arg("yaml"), py::arg("profile") = "paper")
      .def_static(
          "from_profile", [](const std::string& name) { return profile_config_or_input_error(name, "<profile>"); },
          py::arg("name"), "The defaults of a profile: paper (the reference's semantics) or strict")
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
      .def_readwrite("profile", &EngineConfig::profile)
      .def_readwrite("cadence_steps", &EngineConfig::cadence_steps)
      .def_readwrite("tracking_model", &EngineConfig::tracking_model)
      .def_readwrite("inflow", &EngineConfig::inflow)
      .def_readwrite("reinit", &EngineConfig::reinit)
      .def_readwrite("min_area_m2", &EngineConfig::min_area_m2)
      .def_readwrite("safety", &EngineConfig::safety);
}

}  // namespace py_binding
}  // namespace umbra
