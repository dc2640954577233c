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
      .def_readwrite("min_occluded_area_m2", &SafetyConfig::min_occluded_area_m2);
  py::class_<EngineConfig>(m, "EngineConfig", "Engine parameters; from_yaml/to_yaml hold every one")
      .def(py::init<>())
      .def_static("from_yaml", &config_from_yaml_file, py::arg("path"))
      .def_static(
          "from_yaml_string", [](const std::string& y) { return config_from_yaml_string(y, "<string>"); },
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
}

}  // namespace py_binding
}  // namespace umbra
