#include "umbra/occlusion_model.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "umbra/error.hpp"

namespace umbra {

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
  compute(step, ego, occluders, targets, res);
  for (char c : visible_obstacle_) res.visible_obstacles += c;
  res.step_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  return res;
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
