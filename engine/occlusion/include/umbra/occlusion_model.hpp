// What every occlusion model provides: the grid (GridOcclusion, the default)
// and the exact-polygon variant (PolygonOcclusion) both derive from it, so a
// replay, a benchmark or a comparison drives either through this face.
//
// A model must provide (the virtual functions):
//   compute()       one step's visibility, tracking and areas, after the
//                   shared checks below; it marks visible targets with
//                   mark_visible() and may rely on the ego state being finite
//   reset()         forget the tracking history
//   variant()       its name, "grid" or "polygon"
//   road_area_m2()  the road's area, overlaps counted once
//   cell_count()    its cells (0 for a model without cells)
// It guarantees (the base class enforces what it can):
//   - step() checks the ego state (InputError when not finite or beyond
//     kMaxLocalCoordinateM of the map), times the step and counts the
//     visible obstacles; outlines that are not usable() are skipped, never
//     an error;
//   - the local frame is the centre of the network's bounds for every model,
//     so one Outlines feeds any of them;
//   - the result depends on the set of outlines, not their order, and is the
//     same for any thread count.
// Threading: one step() at a time per model; a model may use worker threads
// inside step() (EngineConfig::threads) and is idle between calls. Distinct
// models may step concurrently.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "umbra/config.hpp"
#include "umbra/outlines.hpp"
#include "umbra/road_network.hpp"

namespace umbra {

struct EgoState {
  Vec2 position{0, 0};  // ego reference point (world, m); the sensors are mounted relative to it
  double orientation_rad = 0;
  double velocity_mps = 0;
};

// Where one sensor is and looks at one step (world frame).
struct SensorPose {
  Vec2 position{0, 0};
  double heading_rad = 0;
};
// The mount placed on the ego: position + R(orientation) * (x_m, y_m),
// heading orientation + yaw_rad. A mount at (0, 0, 0) gives the ego's own
// position and heading exactly.
SensorPose sensor_pose(const EgoState& ego, const SensorMount& m);

struct StepResult {
  int step = 0;
  double visible_area_m2 = 0;
  double occluded_area_m2 = 0;             // tracked occluded, inside sensor range
  double occluded_area_all_m2 = 0;         // tracked occluded, whole road
  double memoryless_occluded_area_m2 = 0;  // not visible, inside range (the baseline)
  int visible_obstacles = 0;
  // An occluder whose outline holds a sensor (a replayed ego overlapping an
  // obstacle) occludes nothing for that sensor this step: the owner (-1:
  // none), the first one if several.
  int sensor_inside = -1;
  double step_us = 0;
};

class OcclusionModel {
 public:
  virtual ~OcclusionModel();
  OcclusionModel(const OcclusionModel&) = delete;
  OcclusionModel& operator=(const OcclusionModel&) = delete;

  // One step: `occluders` cast shadows, `targets` are tested for visibility
  // (their owners index visible_obstacle()); both in the local frame.
  StepResult step(int step, const EgoState& ego, const Outlines& occluders, const Outlines& targets);
  virtual void reset() = 0;
  virtual const char* variant() const = 0;
  virtual double road_area_m2() const = 0;
  virtual std::size_t cell_count() const = 0;

  // Static occluder segments (e.g. from an OctoMap), world frame.
  void set_static_segments(const std::vector<std::array<Vec2, 2>>& segments);
  // Number of obstacle ids that step() may report (owners < n).
  void set_obstacle_capacity(std::size_t n) {
    visible_obstacle_.assign(n, 0);
    sensor_inside_.assign(n, 0);
    parity_.assign(n, 0);
  }
  // Of the last step: per owner, whether some part of its outline was seen.
  const std::vector<char>& visible_obstacle() const { return visible_obstacle_; }
  Vec2 origin() const { return origin_; }
  Vec2 to_local(const Vec2& p) const { return p - origin_; }
  const EngineConfig& config() const { return cfg_; }
  // The sensors (effective_sensors(config()), at least one, at most kMaxSensors).
  const std::vector<SensorMount>& sensors() const { return sensors_; }
  // Where each sensor (sensors() order) was at the last step, world frame;
  // zero before the first.
  std::span<const SensorPose> sensor_poses() const { return {poses_.data(), sensors_.size()}; }
  const RoadNetwork& network() const { return net_; }

 protected:
  // Throws InputError (naming `file`) for a configuration out of range
  // (check_config), std::invalid_argument for a time step that is not a
  // positive number of seconds (the reader rejects such files; in code it
  // is misuse).
  OcclusionModel(const RoadNetwork& net, const EngineConfig& cfg, double dt_s, const std::string& file);
  virtual void compute(int step, const EgoState& ego, const Outlines& occluders, const Outlines& targets,
                       StepResult& res) = 0;
  // Whether this step grows the tracked set (tracking on, initialised, and
  // the step on the update_every cadence); otherwise the tracked set only
  // loses what is seen.
  bool tracking_update_due(int step) const { return cfg_.tracking && initialised_ && step % cfg_.update_every == 0; }
  // Whether an occluder outline of this owner casts shadows for sensor k
  // this step: not when its outline holds that sensor (step() finds those
  // first).
  bool occludes(std::int32_t owner, std::size_t k) const {
    return owner < 0 || static_cast<std::size_t>(owner) >= sensor_inside_.size() ||
           !((sensor_inside_[static_cast<std::size_t>(owner)] >> k) & 1u);
  }
  bool already_visible(std::int32_t owner) const {
    return owner >= 0 && static_cast<std::size_t>(owner) < visible_obstacle_.size() &&
           visible_obstacle_[static_cast<std::size_t>(owner)];
  }
  void mark_visible(std::int32_t owner) {
    if (owner >= 0 && static_cast<std::size_t>(owner) < visible_obstacle_.size())
      visible_obstacle_[static_cast<std::size_t>(owner)] = 1;
  }

  const RoadNetwork& net_;
  EngineConfig cfg_;
  double dt_s_;
  std::string file_;  // for messages
  Vec2 origin_{0, 0};
  std::vector<Segment> static_segments_;
  bool initialised_ = false;                     // tracking has a history
  std::vector<SensorMount> sensors_;             // effective_sensors(cfg_)
  std::array<SensorPose, kMaxSensors> poses_{};  // this step's, world frame (first sensors_.size())

 private:
  void find_sensor_inside(std::size_t k, const Vec2& sensor_local, const Outlines& occluders);
  std::vector<char> visible_obstacle_;
  // Per owner, this step: bit k set when its outline holds sensor k.
  std::vector<std::uint8_t> sensor_inside_;
  std::vector<char> parity_;  // per owner: the ray crossings of find_sensor_inside (scratch)
};

// Propagation speed of hidden road users on a lanelet (both models): its
// speed limit when configured and given, else by lanelet type.
double propagation_speed_mps(const Lane& l, const EngineConfig& c);

}  // namespace umbra
