// A sampling-based Frenet planner in the spirit of Frenetix, to close the
// loop around the occlusion module: candidates from quintic lateral and
// quartic longitudinal polynomials along the reference path, checked for
// kinematic limits, the road and collisions with the predicted boxes of the
// obstacles the ego knows about, sorted by cost. The caller (umbra drive)
// then walks them in cost order through the risk check.
//
// Complexity per plan(): O(end times * offsets * speeds * steps * (road
// lanes + obstacles)); the cheap checks (kinematics in the Frenet frame)
// come first, so a rejected candidate costs little. Preconditions: the reference path is at least as long
// as the distance the ego can cover in the horizon (past its end the path is
// extrapolated along the last segment).
#pragma once

#include <functional>
#include <limits>
#include <span>
#include <vector>

#include "umbra/curvilinear_frame.hpp"
#include "umbra/risk.hpp"
#include "umbra/road_network.hpp"

namespace umbra {

// Sampling and vehicle parameters, after the reference's Frenetix planner
// (docs/reproduction.md, "The planner"): a BMW 320i, 8 end times x 10 end
// speeds x 10 end offsets = 800 candidates per cycle.
struct PlannerConfig {
  // Desired speed: 0 takes the goal's velocity interval (its midpoint, when
  // the planning problem gives one), else the start lanelet's speed limit,
  // else urban_speed_mps. A positive value is used as given.
  double desired_speed_mps = 0.0;
  double urban_speed_mps = 50.0 / 3.6;  // a German town's limit, when nothing else gives a speed
  int speed_count = 10;                 // end speeds 0 .. v + max_accel_mps2 * speed_reach_s, evenly spaced
  double speed_reach_s = 0.5;           // the top end speed: what max_accel_mps2 adds in this time (v + a_max/2)
  double horizon_s = 3.0;               // trajectory length (the risk horizon)
  std::vector<double> end_times_s{0.8, 1.1, 1.4, 1.7, 2.0, 2.3, 2.6, 3.0};  // when the targets are reached
  // End offsets from the reference path: 10 evenly over +-3 m.
  std::vector<double> lateral_offsets_m{-3.0, -7.0 / 3, -5.0 / 3, -1.0, -1.0 / 3, 1.0 / 3, 1.0, 5.0 / 3, 7.0 / 3, 3.0};
  // BMW 320i (CommonRoad vehicle type 2).
  double ego_length_m = 4.508, ego_width_m = 1.61, wheelbase_m = 2.578;
  double max_accel_mps2 = 11.5;           // longitudinal limit, both ways (the reference's a_max)
  double max_steering_angle_rad = 1.066;  // curvature limit tan(angle) / wheelbase (0.70 1/m)
  // Yaw rate limit: yaw rate (its mean over 0.3 s) at most max_accel_mps2 /
  // speed (the lateral acceleration the tyres allow).
  bool check_yaw_rate = true;
  // Cost weights (the reference's): integrated squared lateral and
  // longitudinal jerk, squared end-speed difference to the desired speed,
  // mean squared distance to the reference path, summed collision
  // probability with the predicted obstacles.
  double w_lat_jerk = 0.5, w_lon_jerk = 0.1, w_velocity = 0.1, w_distance = 10.0, w_collision_probability = 0.05;
  // Collision probability of a predicted obstacle at one step: a Gaussian of
  // this standard deviation (m) over the gap between its box and the ego's
  // (the ego's taken as aligned with it: cheap, and exact when following).
  double prediction_sigma_m = 1.0;
  // Obstacles slower than this are checked as hard collisions; faster ones
  // enter only through the collision-probability cost (the `paper` profile:
  // 2 m/s, the reference's rule; `strict`: infinity, every obstacle hard).
  double hard_check_below_mps = 2.0;
  // Cost per step at which a candidate's box (grown by obstacle_margin_m)
  // overlaps the predicted box of an obstacle the hard check leaves out: a
  // candidate on collision course with a visible moving obstacle's
  // prediction stays feasible (the reference's soft rule) but ranks after
  // every drivable one that is not (the largest other costs, the jerk of a
  // 3 m lateral step in 0.8 s, are about 1e4), and among those on collision
  // course the ones overlapping fewer steps come first. 0 turns it off (the
  // reference's collision-probability cost alone).
  double w_predicted_collision = 1e6;
  double obstacle_margin_m = 0.3;  // added to the ego box for the hard check
  // Cost per squared second by which a candidate would enter the goal
  // region after its deadline (PlannerStop): umbra's closed loop, not the
  // reference's (which has no goal time); 0 turns it off. At 1000, 0.1 s
  // late (10) outweighs the longitudinal jerk of a 5 m/s speed ramp over
  // 1.4 s instead of 3 s (about 11 against 1.1, so a goal at stake wins
  // over comfort); the shared set's outcomes stop changing from there on
  // (docs/reproduction.md, "Whole scenario sets").
  double w_goal_late = 1000.0;
  double max_curvature_1pm() const;
};

// A point on the reference path to stop at (a goal region reached before its
// time interval opens). While active, each candidate's desired end speed is
// max(floor_mps, min(desired_speed_mps, sqrt(2 decel_mps2 D))), D >= 0 the
// distance from the candidate's end (at the horizon) to s_stop_m: the speed
// from which it still stops there at decel_mps2, so the candidates that slow
// down in time are the cheap ones; floor_mps, the average speed that reaches
// the stop when the interval opens, wins when the ego is late.
//
// entry_m and deadline_s (from now; 0: none) say where the goal region must
// be entered and by when: a candidate that would enter later pays
// PlannerConfig::w_goal_late per squared second of delay (its end speed
// alone does not tell a slow ramp from a fast one). Past the horizon it is
// taken to speed up at decel_mps2 to the desired speed (or the floor) and
// hold it. One that meets the goal within its horizon (the planner's
// GoalTest) is not late; one that leaves the region behind (exit_m) without
// meeting it, or ends inside it faster than the goal's velocity interval,
// misses it and counts as the longest delay.
struct PlannerStop {
  bool active = false;
  double s_stop_m = 0;
  double decel_mps2 = 3.0;  // comfortable braking toward the stop (m/s^2)
  double floor_mps = 0;     // never aim below this
  double entry_m = 0;       // arc length at which the region counts as entered
  double deadline_s = 0;    // time left to enter it (s; 0: no deadline)
  // The goal's velocity interval (m/s).
  double entry_lo_mps = 0, entry_hi_mps = std::numeric_limits<double>::infinity();
  double exit_m = std::numeric_limits<double>::infinity();  // arc length past which the region is left behind
};

// Whether a state `steps_ahead` steps from now meets the goal (position,
// time, velocity, orientation: the closed loop's CommonRoad check).
using GoalTest =
    std::function<bool(int steps_ahead, const Vec2& position, double orientation_rad, double velocity_mps)>;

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
  double speed_mps = 0;  // its speed now: slow ones are hard-checked (PlannerConfig::hard_check_below_mps)
};

// An end time T with its powers T^3, T^4, T^5 (the polynomials'
// denominators), computed once per planner.
struct EndTimePowers {
  double t, t3, t4, t5;
};

class FrenetPlanner {
 public:
  // dt_s: the step of the trajectories (the scenario's). Throws
  // std::invalid_argument for an empty sampling set or a non-positive dt.
  FrenetPlanner(const RoadNetwork& net, const CurvilinearFrame& gamma, std::vector<int> route_lanes,
                const PlannerConfig& cfg, double dt_s);

  // Candidates per cycle: end times x offsets x speed_count.
  int candidates() const { return candidates_; }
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
  // A point to stop at for the next plan() calls (the closed loop's goal_stop).
  void set_stop(const PlannerStop& stop) { stop_ = stop; }
  // The goal check for the stop's goal term (none: the delay alone decides).
  void set_goal_test(GoalTest test) { goal_test_ = std::move(test); }
  // Room for this many forecasts per plan() (their per-cycle tables): with
  // it, plan() allocates nothing for up to that many (a closed loop's pool).
  void reserve_forecasts(std::size_t forecasts);
  const PlannerConfig& config() const { return cfg_; }
  // The road check of one point: whether a drivable (not walkable) lanelet
  // holds p. The lanes near the route are tried first; inside the route's
  // corridor they are every lane there is, elsewhere the network's index
  // answers. Uses the planner's query buffers: not thread-safe.
  bool drivable_at(const Vec2& p) const;

 private:
  // Steps of plan(), in order (docs/design.md, "The planning cycle").
  void fill_tables();
  void fill_forecast_directions(std::span<const ObstacleForecast> obstacles);
  void set_target_speeds(double v_now);
  void sample(int c, const FrenetState& start, const EndTimePowers& t_end, double d_end, double v_end);
  bool kinematics_ok(int c) const;
  void to_world(int c);
  bool on_road(int c) const;
  double goal_delay_s(int c) const;
  double time_to_cover(double distance_m, double v_mps) const;
  struct CentreBox {
    double x0 = 0, x1 = 0, y0 = 0, y1 = 0;
  };
  CentreBox centre_box(int c) const;
  double skip_distance_m(const ObstacleForecast& o) const;
  bool far_apart(const CentreBox& box, std::size_t oi, double need_m) const;
  void score(int c, const CentreBox& box, std::span<const ObstacleForecast> obstacles);
  bool collision_free(int c, const CentreBox& box, std::span<const ObstacleForecast> obstacles);
  const Vec2* ego_directions(int c);
  void store_sorted();
  void store_fallback(int brake);
  std::size_t at(int c, int k) const {
    return static_cast<std::size_t>(c) * static_cast<std::size_t>(steps_) + static_cast<std::size_t>(k);
  }

  const RoadNetwork& net_;
  CurvilinearFrame gamma_;
  std::vector<int> route_lanes_;
  // The road check: the drivable lanes of the route, beside it, then every
  // other one that meets the corridor (the route's lanes' boxes, grown),
  // inside which they are all the lanes there are.
  std::vector<int> road_lanes_;
  std::vector<Box2> corridor_;
  mutable RoadNetwork::LaneQuery road_query_;  // the road check's buffers (no allocation once grown)
  PlannerConfig cfg_;
  // The ego box of the collision tests, grown by obstacle_margin_m, and the
  // gap (m) between boxes as if aligned beyond which the real (rotated) ones
  // cannot overlap: half its diagonal.
  double box_length_m_ = 0, box_width_m_ = 0, overlap_gap_m_ = 0;
  double dt_s_;
  int steps_, candidates_;
  // Every candidate of a cycle, [c * steps + t], sized once.
  std::vector<FrenetState> cf_;
  std::vector<double> cx_, cy_, ch_, cv_;
  std::vector<double> ccost_, cv_end_, ct_end_, cjerk_;
  std::vector<unsigned char> cdrivable_, cok_;
  std::vector<double> speeds_;
  std::vector<int> order_;
  TrajectoryBatch feasible_, rejected_, fallback_;
  std::vector<double> cost_;
  std::vector<FrenetState> frenet_;  // feasible, [i * steps + t]
  std::vector<FrenetState> fallback_frenet_;
  PlannerStop stop_;
  GoalTest goal_test_;
  // Tables of fill_tables() (sized once) and fill_forecast_directions() (per
  // cycle, reusing their capacity), the candidate's directions of
  // collision_free() ([step]).
  std::vector<EndTimePowers> end_powers_;
  std::vector<double> step_pow4_, step_pow5_, segment_heading_;
  std::vector<std::size_t> forecast_begin_;
  std::vector<Vec2> forecast_dir_, ego_dir_;
  int ego_dir_of_ = -1;                          // the candidate ego_dir_ holds (ego_directions)
  std::vector<Vec2> forecast_lo_, forecast_hi_;  // per forecast: its centres' bounding box
  std::vector<double> forecast_skip_m_;          // per forecast: skip_distance_m
  std::vector<double> forecast_touch_m_;         // per forecast: its box and the grown ego box cannot meet beyond this
};

}  // namespace umbra
