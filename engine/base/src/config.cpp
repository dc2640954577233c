#include "umbra/config.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "umbra/error.hpp"

namespace umbra {
namespace {
// More worker threads than this is a typo, not a machine (TBB sizes per-slot
// structures by it).
constexpr int kMaxThreads = 1024;
// A module that runs less often than every 10 s is not a safety module.
constexpr int kMaxCadenceSteps = 100;

// check_config(), the safety part: the choices spelled as words, the search area.
void check_safety_config(const SafetyConfig& s, const std::string& path) {
  auto one_of = [&](const std::string& v, const char* key, const char* a, const char* b) {
    if (v != a && v != b)
      throw InputError(path, 0, std::string(key) + " must be " + a + " or " + b + ", not '" + v + "'");
  };
  one_of(s.vehicle_fit, "vehicle_fit", "partial", "whole");
  one_of(s.vehicle_order, "vehicle_order", "nearest", "front");
  one_of(s.harm_parties, "harm_parties", "phantom", "both");
  one_of(s.fallback, "fallback", "feasible", "collision_free");
  if (!(s.vehicle_search_begin_m <= s.vehicle_search_end_m) || !std::isfinite(s.vehicle_search_begin_m) ||
      !std::isfinite(s.vehicle_search_end_m))
    throw InputError(path, 0, "vehicle_search_begin_m must be finite and at most vehicle_search_end_m");
  for (double v : {s.prediction_length_scale, s.prediction_width_scale, s.turn_window_m})
    if (!(v > 0) || !std::isfinite(v))
      throw InputError(path, 0, "prediction_length_scale, prediction_width_scale and turn_window_m must be positive");
  if (!(s.turn_probe_m >= 0) || !std::isfinite(s.turn_probe_m) || !std::isfinite(s.turn_min_angle_rad))
    throw InputError(path, 0, "turn_probe_m must be >= 0 and turn_min_angle_rad finite");
  if (!(s.track_reach_accel_mps2 >= 0) || !std::isfinite(s.track_reach_accel_mps2))
    throw InputError(path, 0, "track_reach_accel_mps2 must be finite and >= 0");
}

}  // namespace

EngineConfig profile_config(const std::string& name) {
  EngineConfig c;
  c.profile = name;
  if (name == "paper") return c;
  if (name != "strict") throw std::invalid_argument("unknown profile '" + name + "' (paper or strict)");
  // umbra's stricter choices, each an over-approximation of the reference's.
  SafetyConfig& s = c.safety;
  s.harm_parties = "both";
  s.vehicle_fit = "whole";
  s.vehicle_order = "front";
  s.vehicle_search_begin_m = 0.0;
  s.vehicle_point_min_ahead_m = 0.0;
  s.pedestrians_on_walkable = true;
  s.pedestrians_behind_buildings = true;
  s.fallback = "collision_free";
  return c;
}

std::vector<SensorMount> effective_sensors(const EngineConfig& c) {
  if (!c.sensors.empty()) return c.sensors;
  SensorMount m;
  m.range_m = c.sensor_range_m;
  m.fov_deg = c.sensor_fov_deg;
  return {m};
}

double sensor_reach_m(const EngineConfig& c) {
  double reach = 0;
  for (const SensorMount& m : effective_sensors(c)) reach = std::max(reach, std::hypot(m.x_m, m.y_m) + m.range_m);
  return reach;
}

void check_sensor_mount(const SensorMount& m, const std::string& path, int line) {
  if (!(m.range_m > 0) || !std::isfinite(m.range_m))
    throw InputError(path, line, "a sensor's range_m must be a positive number");
  if (!(m.fov_deg > 0 && m.fov_deg <= 360)) throw InputError(path, line, "a sensor's fov_deg must be in (0, 360]");
  // Offsets farther than the range of any map make no sense and would lose
  // the float precision of the depth buffers.
  if (!(std::abs(m.x_m) <= kMaxSensorOffsetM && std::abs(m.y_m) <= kMaxSensorOffsetM))
    throw InputError(path, line,
                     "a sensor's x_m and y_m must be finite and within " + std::to_string(kMaxSensorOffsetM) + " m");
  if (!std::isfinite(m.yaw_rad)) throw InputError(path, line, "a sensor's yaw_rad must be a finite number");
}

void check_config(const EngineConfig& c, const std::string& path) {
  if (c.profile != "paper" && c.profile != "strict")
    throw InputError(path, 0, "profile must be paper or strict, not '" + c.profile + "'");
  if (c.cadence_steps < 1 || c.cadence_steps > kMaxCadenceSteps)
    throw InputError(path, 0, "cadence_steps must be in [1, " + std::to_string(kMaxCadenceSteps) + "]");
  check_safety_config(c.safety, path);
  auto positive = [&](double v, const char* k) {
    if (!(v > 0) || !std::isfinite(v)) throw InputError(path, 0, std::string(k) + " must be a positive number");
  };
  positive(c.resolution_m, "resolution_m");
  positive(c.sensor_range_m, "sensor_range_m");
  // Written so that NaN fails too.
  if (!(c.sensor_fov_deg > 0 && c.sensor_fov_deg <= 360))
    throw InputError(path, 0, "sensor_fov_deg must be in (0, 360]");
  if (c.sensors.size() > kMaxSensors)
    throw InputError(path, 0,
                     "at most " + std::to_string(kMaxSensors) + " sensors, not " + std::to_string(c.sensors.size()));
  for (const SensorMount& m : c.sensors) check_sensor_mount(m, path, 0);
  if (!std::isfinite(c.sensor_height_m)) throw InputError(path, 0, "sensor_height_m must be a finite number");
  if (!(c.occluder_band_m >= 0) || !std::isfinite(c.occluder_band_m))
    throw InputError(path, 0, "occluder_band_m must be a finite number >= 0");
  if (c.update_every < 1) throw InputError(path, 0, "update_every must be at least 1");
  if (c.tracking_model != "disc" && c.tracking_model != "along_s")
    throw InputError(path, 0, "tracking_model must be disc or along_s, not '" + c.tracking_model + "'");
  if (!(c.min_area_m2 >= 0) || !std::isfinite(c.min_area_m2))
    throw InputError(path, 0, "min_area_m2 must be a finite number >= 0");
  if (c.reinit != "lanelet" && c.reinit != "global" && c.reinit != "none")
    throw InputError(path, 0, "reinit must be lanelet, global or none, not '" + c.reinit + "'");
  for (double v : {c.speed_urban_mps, c.speed_sidewalk_mps, c.speed_country_mps, c.speed_highway_mps, c.speed_other_mps,
                   c.lateral_speed_mps})
    if (!(v >= 0) || !std::isfinite(v)) throw InputError(path, 0, "speeds must be finite and not negative");
  if (c.max_cells < 1) throw InputError(path, 0, "max_cells must be at least 1");
  if (c.max_columns < 1) throw InputError(path, 0, "max_columns must be at least 1");
  if (!(c.polygon_road_buffer_m >= 0) || !std::isfinite(c.polygon_road_buffer_m))
    throw InputError(path, 0, "polygon_road_buffer_m must be a finite number >= 0");
  if (!(c.polygon_min_area_m2 >= 0) || !std::isfinite(c.polygon_min_area_m2))
    throw InputError(path, 0, "polygon_min_area_m2 must be a finite number >= 0");
  positive(c.polygon_chain_length_m, "polygon_chain_length_m");
  if (c.polygon_sensor_vertices < 16 || c.polygon_sensor_vertices > 1'000'000)
    throw InputError(path, 0, "polygon_sensor_vertices must be in [16, 1000000]");
  if (c.polygon_circle_vertices < 8 || c.polygon_circle_vertices > 1'000'000)
    throw InputError(path, 0, "polygon_circle_vertices must be in [8, 1000000]");
  if (c.polygon_buffer_quadrant_segments < 1 || c.polygon_buffer_quadrant_segments > 1000)
    throw InputError(path, 0, "polygon_buffer_quadrant_segments must be in [1, 1000]");
  if (c.polygon_max_chains < 1) throw InputError(path, 0, "polygon_max_chains must be at least 1");
  if (c.threads < 0 || c.threads > kMaxThreads)
    throw InputError(path, 0, "threads must be in [0, " + std::to_string(kMaxThreads) + "] (0 = all cores)");
}

}  // namespace umbra
