// A sampling-based Frenet planner in the spirit of Frenetix, to close the
// loop around the occlusion module: candidates from quintic lateral and
// quartic longitudinal polynomials along the reference path, checked for
// kinematic limits, the road and collisions with the predicted boxes of the
// obstacles the ego knows about, sorted by cost. The caller (umbra drive)
// then walks them in cost order through the risk check.
//
// Complexity per plan(): O(end times * offsets * speeds * steps * (route
// lanes + obstacles)). Preconditions: the reference path is at least as long
// as the distance the ego can cover in the horizon (past its end the path is
// extrapolated along the last segment).
#pragma once

#include <span>
#include <vector>

#include "umbra/curvilinear_frame.hpp"
#include "umbra/risk.hpp"
#include "umbra/road_network.hpp"

namespace umbra {

struct PlannerConfig {
  double desired_speed_mps = 10.0;                        // highest target speed
  double speed_step_mps = 1.0;                            // target speeds 0, step, ..., desired
  double horizon_s = 3.0;                                 // trajectory length (the risk horizon)
  std::vector<double> end_times_s{1.0, 2.0, 3.0};         // when the target speed and offset are reached
  std::vector<double> lateral_offsets_m{-0.5, 0.0, 0.5};  // end offsets from the reference path
  double max_accel_mps2 = 3.0;                            // longitudinal limits
  double max_decel_mps2 = 8.0;
  double max_curvature_1pm = 0.3;  // path curvature limit
  double w_jerk = 0.05;            // cost weights: integrated squared jerk (lon + lat),
  double w_speed = 1.0;            // squared end speed below the desired speed,
  double w_offset = 2.0;           // mean squared offset from the path
  double obstacle_margin_m = 0.3;  // added to the ego box for the collision check with obstacles
  double ego_length_m = 4.508, ego_width_m = 1.61;
};

// The ego in the frame of the reference path: arc length s, offset d, and
// their first two time derivatives.
struct FrenetState {
  double s = 0, s_d = 0, s_dd = 0;
  double d = 0, d_d = 0, d_dd = 0;
};

// An obstacle's predicted box per step (world frame), step 0 = now.
struct ObstacleForecast {
  int obstacle = -1;  // index into the scenario's obstacles (-1: none given)
  std::vector<Vec2> centre;
  std::vector<double> heading_rad;
  double length_m = 0, width_m = 0;
};

class FrenetPlanner {
 public:
  // dt_s: the step of the trajectories (the scenario's). Throws
  // std::invalid_argument for an empty sampling set or a non-positive dt.
  FrenetPlanner(const RoadNetwork& net, const CurvilinearFrame& gamma, std::vector<int> route_lanes,
                const PlannerConfig& cfg, double dt_s);

  // Samples every candidate from `start`; `feasible()` holds those that pass
  // the kinematic, road and collision checks, sorted by cost (stable: equal
  // costs keep their sampling order), `rejected()` the others.
  void plan(const FrenetState& start, std::span<const ObstacleForecast> obstacles);

  const TrajectoryBatch& feasible() const { return feasible_; }
  const TrajectoryBatch& rejected() const { return rejected_; }
  // Frenet state of feasible trajectory i at step t (to start the next cycle from).
  const FrenetState& frenet(int i, int t) const;
  double cost(int i) const { return cost_[static_cast<std::size_t>(i)]; }
  // The candidate that brakes hardest among those that stay on the road and
  // within the kinematic limits (ignoring collisions): the last resort when
  // nothing is feasible. Index into `fallback_batch()` (a batch of one).
  const TrajectoryBatch& fallback_batch() const { return fallback_; }
  const FrenetState& fallback_frenet(int t) const { return fallback_frenet_[static_cast<std::size_t>(t)]; }
  bool has_fallback() const { return fallback_.count == 1; }
  int steps() const { return steps_; }
  const CurvilinearFrame& reference() const { return gamma_; }
  const PlannerConfig& config() const { return cfg_; }

 private:
  // One sampled candidate: its trajectory, checks and cost (defined in the .cpp).
  struct Sample;
  // Steps of plan(), in order.
  std::vector<double> target_speeds() const;
  Sample sample(const FrenetState& start, double t_end, double d_end, double v_end) const;
  bool collision_free(const Sample& c, std::span<const ObstacleForecast> obstacles) const;
  void store_sorted(const std::vector<Sample>& all);
  void store_fallback(const Sample* brake);

  const RoadNetwork& net_;
  CurvilinearFrame gamma_;
  std::vector<int> route_lanes_;
  PlannerConfig cfg_;
  double dt_s_;
  int steps_;
  TrajectoryBatch feasible_, rejected_, fallback_;
  std::vector<double> cost_;
  std::vector<FrenetState> frenet_;  // feasible, [i * steps + t]
  std::vector<FrenetState> fallback_frenet_;
};

}  // namespace umbra
