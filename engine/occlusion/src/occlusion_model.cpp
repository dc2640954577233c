#include "umbra/occlusion_model.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "umbra/error.hpp"

namespace umbra {

// sensor_inside_ keeps one bit per sensor in a byte.
static_assert(kMaxSensors <= 8, "sensor_inside_ holds the sensors as the bits of one byte");

OcclusionModel::OcclusionModel(const RoadNetwork& net, const EngineConfig& cfg, double dt_s, const std::string& file)
    : net_(net), cfg_(cfg), dt_s_(dt_s), file_(file) {
  check_config(cfg, file);
  // The reader rejects a file's bad time step (InputError with its line);
  // one that reaches here was passed in code: misuse, as in SafetyModule
  // and FrenetPlanner.
  if (!(dt_s > 0.0) || !std::isfinite(dt_s))
    throw std::invalid_argument("the time step must be a positive number of seconds");
  const Box2 bounds = net.bounds();
  origin_ = 0.5 * (bounds.lo + bounds.hi);
  sensors_ = effective_sensors(cfg);
}

SensorPose sensor_pose(const EgoState& ego, const SensorMount& m) {
  const double c = std::cos(ego.orientation_rad), s = std::sin(ego.orientation_rad);
  SensorPose p;
  p.position = ego.position + Vec2(c * m.x_m - s * m.y_m, s * m.x_m + c * m.y_m);
  p.heading_rad = ego.orientation_rad + m.yaw_rad;
  return p;
}

OcclusionModel::~OcclusionModel() = default;

void OcclusionModel::set_static_segments(const std::vector<std::array<Vec2, 2>>& segments) {
  static_segments_ = local_segments(segments, origin_);
}

StepResult OcclusionModel::step(int step, const EgoState& ego, const Outlines& occluders, const Outlines& targets) {
  const auto t0 = std::chrono::steady_clock::now();
  // An ego state that is not finite (or absurdly far away) has no meaningful
  // view, and NaN would index a depth buffer out of bounds: reject it.
  const Vec2 s = ego.position - origin_;
  if (!(std::abs(s.x()) <= kMaxLocalCoordinateM && std::abs(s.y()) <= kMaxLocalCoordinateM) ||
      !std::isfinite(ego.orientation_rad) || !std::isfinite(ego.velocity_mps))
    throw InputError(file_, 0,
                     "step " + std::to_string(step) + ": ego state (" + std::to_string(ego.position.x()) + ", " +
                         std::to_string(ego.position.y()) + ", " + std::to_string(ego.orientation_rad) + " rad, " +
                         std::to_string(ego.velocity_mps) + " m/s) is not finite or more than 1e9 m from the map");
  StepResult res;
  res.step = step;
  std::fill(visible_obstacle_.begin(), visible_obstacle_.end(), 0);
  std::fill(sensor_inside_.begin(), sensor_inside_.end(), 0);
  for (std::size_t k = 0; k < sensors_.size(); ++k) {
    poses_[k] = sensor_pose(ego, sensors_[k]);
    find_sensor_inside(k, poses_[k].position - origin_, occluders);
  }
  // They count as seen (the ego touches them).
  for (std::size_t k = 0; k < sensor_inside_.size(); ++k)
    if (sensor_inside_[k]) {
      visible_obstacle_[k] = 1;
      if (res.sensor_inside < 0) res.sensor_inside = static_cast<int>(k);
    }
  compute(step, ego, occluders, targets, res);
  for (char c : visible_obstacle_) res.visible_obstacles += c;
  res.step_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

// step(): the owners whose outline holds sensor k: rays from it to +x, -x,
// +y and -y each cross their segments an odd number of times (all four, so
// that an open outline, e.g. a single wall segment, never counts), or it lies
// in one of their circles. They occlude nothing for that sensor this step
// (bit k of sensor_inside_). O(occluder outlines).
void OcclusionModel::find_sensor_inside(std::size_t k, const Vec2& sensor_local, const Outlines& occluders) {
  std::fill(parity_.begin(), parity_.end(), 0);
  const double px = sensor_local.x(), py = sensor_local.y();
  const std::size_t n = sensor_inside_.size();
  constexpr char kAllRays = 0xF;
  const auto bit = static_cast<std::uint8_t>(1u << k);
  for (const Segment& g : occluders.segments) {
    if (g.owner < 0 || static_cast<std::size_t>(g.owner) >= n || !usable(g)) continue;
    char& bits = parity_[static_cast<std::size_t>(g.owner)];
    const double ax = g.ax, ay = g.ay, bx = g.bx, by = g.by;
    if ((ay > py) != (by > py)) bits ^= ax + (py - ay) * (bx - ax) / (by - ay) > px ? 1 : 2;
    if ((ax > px) != (bx > px)) bits ^= ay + (px - ax) * (by - ay) / (bx - ax) > py ? 4 : 8;
  }
  for (std::size_t i = 0; i < n; ++i)
    if (parity_[i] == kAllRays) sensor_inside_[i] |= bit;
  for (const Circle& c : occluders.circles)
    if (c.owner >= 0 && static_cast<std::size_t>(c.owner) < n && usable(c) &&
        std::hypot(c.cx - px, c.cy - py) < c.radius_m)
      sensor_inside_[static_cast<std::size_t>(c.owner)] |= bit;
}

double propagation_speed_mps(const Lane& l, const EngineConfig& c) {
  if (c.speed_from_limit && l.speed_limit_mps) return *l.speed_limit_mps;
  if (l.walkable) return c.speed_sidewalk_mps;
  if (l.has_type(LaneletType::Highway) || l.has_type(LaneletType::Interstate)) return c.speed_highway_mps;
  if (l.has_type(LaneletType::Country)) return c.speed_country_mps;
  if (l.has_type(LaneletType::Urban) || l.has_type(LaneletType::Intersection)) return c.speed_urban_mps;
  return c.speed_other_mps;
}

}  // namespace umbra
