#include "umbra/closed_loop.hpp"
#include "umbra/route.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

#include "umbra/error.hpp"
#include "umbra/geometry.hpp"
#include "umbra/replay.hpp"
#include "umbra/road_network.hpp"
#include "umbra/route.hpp"

namespace umbra {
namespace {

// Without a goal time and obstacles that move, the scenario gives no length.
constexpr int kDefaultSteps = 200;
// An added agent moves along its lanelets for at most this long.
constexpr int kAddedAgentMaxSteps = 2000;
// Goal without a position: reached this close to the end of the reference path.
constexpr double kPathEndGoalM = 5.0;
// A goal given as a single point is reached this close to it.
constexpr double kGoalPointRadiusM = 2.0;

struct Dims {
  double length_m, width_m;
};
Dims dims_of(ObstacleType t) {
  switch (t) {
    case ObstacleType::Pedestrian: return {0.36, 0.65};
    case ObstacleType::Bicycle: return {2.0, 0.9};
    case ObstacleType::Motorcycle: return {2.2, 0.9};
    case ObstacleType::Truck: return {9.0, 2.5};
    case ObstacleType::Bus: return {12.0, 2.5};
    default: return {4.8, 2.0};
  }
}

// Whether shape primitive s holds p (its outline included), without
// building the outline: checked every step.
bool shape_contains(const ShapePrimitive& s, const Vec2& p) {
  switch (s.kind) {
    case ShapePrimitive::Kind::Circle: return (p - s.center).norm() <= s.radius_m;
    case ShapePrimitive::Kind::Polygon: return point_in_polygon(s.points, p);
    case ShapePrimitive::Kind::Rectangle: {
      const Vec2 r = p - s.center;
      const double c = std::cos(s.orientation_rad), sn = std::sin(s.orientation_rad);
      return std::fabs(c * r.x() + sn * r.y()) <= 0.5 * s.length_m &&
             std::fabs(-sn * r.x() + c * r.y()) <= 0.5 * s.width_m;
    }
  }
  return false;
}

bool in_position(const State& g, const RoadNetwork& net, const Vec2& p) {
  for (const ShapePrimitive& s : g.position_shapes) {
    if (shape_contains(s, p)) return true;
  }
  for (Id id : g.position_lanelets)
    if (const auto i = net.index_of(id); i && net.lane(*i).contains(p)) return true;
  return g.position && (p - *g.position).norm() < kGoalPointRadiusM;
}

bool has_position(const State& g) { return g.position || !g.position_shapes.empty() || !g.position_lanelets.empty(); }

// A moving ego is below this speed "standing" when hit.
constexpr double kStandingMps = 0.5;

// Where an added agent starts: the lanelet that holds the point, agrees with
// a given orientation and has its centre line nearest; (s, d) on it.
struct AgentStart {
  int lane = -1;
  double s_m = 0, d_m = 0;
};
AgentStart agent_start(const RoadNetwork& net, const AddedAgent& a) {
  AgentStart st;
  double best = 1e300;
  for (int l : net.lanes_at(a.position)) {
    const Lane& ln = net.lane(l);
    const auto f = ln.frame.project(a.position);
    if (!f) continue;
    if (a.orientation_rad && std::cos(ln.frame.heading(f->s) - *a.orientation_rad) <= 0) continue;
    if (a.type != ObstacleType::Pedestrian && ln.walkable) continue;
    if (std::fabs(f->d) < best) {
      best = std::fabs(f->d);
      st = {l, f->s, f->d};
    }
  }
  if (st.lane < 0)
    throw AgentPlacementError("--add-agent: (" + std::to_string(a.position.x()) + ", " +
                              std::to_string(a.position.y()) + ") is on no lanelet" +
                              (a.orientation_rad ? " in that direction" : ""));
  return st;
}

// Past the end of lanelet `cur` (s beyond its length): the straightest
// successor, s reduced by the lengths passed.
void advance_to_successor(const RoadNetwork& net, int& cur, double& s) {
  while (s > net.lane(cur).length() && !net.lane(cur).successors.empty()) {
    s -= net.lane(cur).length();
    cur = straightest_successor(net, cur);
  }
}

// The agent as a dynamic obstacle: a box of its type's size, moving at
// constant speed along its lanelets from its step to `end`.
Obstacle agent_obstacle(const RoadNetwork& net, const AddedAgent& a, const AgentStart& st, Id id, int end,
                        double dt_s) {
  Obstacle o;
  o.id = id;
  o.role = ObstacleRole::Dynamic;
  o.type = a.type;
  const Dims d = dims_of(a.type);
  ShapePrimitive rect;
  rect.kind = ShapePrimitive::Kind::Rectangle;
  rect.length_m = d.length_m;
  rect.width_m = d.width_m;
  o.shape = {rect};
  int cur = st.lane;
  double s = st.s_m;
  for (int k = a.step; k <= end; ++k) {
    advance_to_successor(net, cur, s);
    const Lane& l = net.lane(cur);
    const double sc_s = std::min(s, l.length());
    State state;
    state.time_step = Interval{static_cast<double>(k), static_cast<double>(k)};
    state.position = l.frame.point(sc_s, std::clamp(st.d_m, -l.frame.half_width(sc_s), l.frame.half_width(sc_s))) +
                     std::max(0.0, s - l.length()) * l.frame.tangent(l.length());
    const double h = a.orientation_rad && k == a.step ? *a.orientation_rad : l.frame.heading(sc_s);
    state.orientation_rad = Interval{h, h};
    state.velocity_mps = Interval{a.velocity_mps, a.velocity_mps};
    if (k == a.step) o.initial_state = state;
    else o.trajectory.push_back(state);
    s += a.velocity_mps * dt_s;
  }
  return o;
}

}  // namespace

const char* to_string(DriveMode m) {
  switch (m) {
    case DriveMode::Ours: return "ours";
    case DriveMode::NoTrack: return "notrack";
    case DriveMode::Baseline: return "baseline";
    case DriveMode::Omniscient: return "omniscient";
    case DriveMode::FrenetixOcclusion: return "frenetix-occlusion";
  }
  return "ours";
}

const char* to_string(DriveOutcome o) {
  switch (o) {
    case DriveOutcome::Goal: return "goal";
    case DriveOutcome::EgoFault: return "ego_fault";
    case DriveOutcome::Struck: return "struck";
    case DriveOutcome::Timeout: return "timeout";
  }
  return "timeout";
}

bool goal_state_reached(const State& g, const RoadNetwork& net, const Vec2& p, double orientation_rad,
                        double velocity_mps, int step) {
  if (has_position(g) && !in_position(g, net, p)) return false;
  if (g.time_step && !g.time_step->contains(step)) return false;
  if (g.velocity_mps && !g.velocity_mps->contains(velocity_mps)) return false;
  if (g.orientation_rad) {
    // An interval of angles: the orientation, wrapped to the interval's start.
    const double lo = g.orientation_rad->lo;
    const double rel = lo + std::fmod(std::fmod(orientation_rad - lo, 2 * M_PI) + 2 * M_PI, 2 * M_PI);
    if (!(rel <= g.orientation_rad->hi + 1e-9)) return false;
  }
  return true;
}

std::optional<std::size_t> find_ego_obstacle(const Scenario& sc, const PlanningProblem& pp) {
  const State& s = pp.initial_state;
  if (!s.position) return std::nullopt;
  const int t0 = s.time_step ? static_cast<int>(s.time_step->lo) : 0;
  std::optional<std::size_t> best;
  double best_d = kEgoObstacleDistanceM;
  for (std::size_t i = 0; i < sc.obstacles.size(); ++i) {
    // A recorded ego is a vehicle that moves: a building, a static obstacle
    // or a pedestrian where the ego starts is a real obstacle.
    if (sc.obstacles[i].role != ObstacleRole::Dynamic || sc.obstacles[i].type == ObstacleType::Pedestrian) continue;
    const auto pose = sc.obstacles[i].pose_at(t0);
    if (!pose) continue;
    const double d = (pose->position - *s.position).norm();
    if (d > best_d) continue;
    if (s.orientation_rad &&
        std::fabs(wrap_angle(pose->orientation_rad - s.orientation_rad->mid())) > kEgoObstacleHeadingRad)
      continue;
    best_d = d;
    best = i;
  }
  return best;
}

double desired_speed(const PlannerConfig& pc, const PlanningProblem& pp, const RoadNetwork& net, int start_lane) {
  if (pc.desired_speed_mps > 0) return pc.desired_speed_mps;
  for (const State& g : pp.goal_states)
    if (g.velocity_mps && g.velocity_mps->hi > 0) return g.velocity_mps->mid();
  if (start_lane >= 0 && net.lane(start_lane).speed_limit_mps && *net.lane(start_lane).speed_limit_mps > 0)
    return *net.lane(start_lane).speed_limit_mps;
  return pc.urban_speed_mps;
}

// The path is sampled this finely to find where it runs through the goal region.
constexpr double kGoalScanStepM = 0.5;

GoalApproach goal_approach(const PlanningProblem& pp, const RoadNetwork& net, const CurvilinearFrame& reference) {
  GoalApproach out;
  for (const State& g : pp.goal_states) {
    if (!g.time_step || !has_position(g)) continue;
    bool found = false;
    for (double s = 0; s <= reference.length(); s += kGoalScanStepM) {
      if (in_position(g, net, reference.point(s))) {
        if (!found) out.s_in_m = s;
        out.s_out_m = s;
        found = true;
      } else if (found) {
        break;  // the first stretch through the region
      }
    }
    if (!found) continue;
    out.valid = true;
    out.first_step = static_cast<int>(std::ceil(g.time_step->lo - 1e-9));
    out.last_step = std::max(out.first_step, static_cast<int>(std::floor(std::min(g.time_step->hi, 1e9) + 1e-9)));
    out.velocity_mps = g.velocity_mps;
    return out;
  }
  return out;
}

PlannerStop goal_stop(const GoalApproach& g, double s_m, double v_mps, int step, double dt_s) {
  PlannerStop stop;
  if (!g.valid || step >= g.last_step || s_m > g.s_out_m) return stop;
  stop.active = true;
  stop.s_stop_m = g.s_in_m + kGoalHoldFraction * (g.s_out_m - g.s_in_m);
  const double entry_m = std::min(stop.s_stop_m, g.s_in_m + kGoalEntryMarginM);
  const int deadline = step < g.first_step ? g.first_step : g.last_step;
  const double left_m = std::max(0.0, entry_m - s_m), left_s = (deadline - step) * dt_s;
  stop.entry_m = entry_m;
  stop.exit_m = g.s_out_m;
  // The delay counts from the window's middle (its last step once that has
  // passed): aiming at the opening would push a late ego to arrive faster
  // than a velocity interval allows.
  const int middle = (g.first_step + g.last_step) / 2;
  stop.deadline_s = ((step < middle ? middle : g.last_step) - step) * dt_s;
  stop.floor_mps = std::max(left_m / left_s, 2 * left_m / left_s - v_mps);
  if (g.velocity_mps) {
    // Arriving faster than the interval allows misses the goal as surely as
    // arriving late: the floor stays inside the interval's upper part.
    const Interval& v = *g.velocity_mps;
    stop.floor_mps = std::clamp(stop.floor_mps, v.lo, v.hi - kGoalSpeedHeadroom * (v.hi - v.lo));
    stop.entry_lo_mps = v.lo;
    stop.entry_hi_mps = v.hi;
  }
  return stop;
}

Scenario with_added_agents(Scenario sc, const RoadNetwork& net, const std::vector<AddedAgent>& agents) {
  Id next_id = 1;
  for (const Obstacle& o : sc.obstacles) next_id = std::max(next_id, o.id + 1);
  for (const Lanelet& l : sc.lanelets) next_id = std::max(next_id, l.id + 1);
  for (const AddedAgent& a : agents) {
    const AgentStart st = agent_start(net, a);
    const int last = std::max(sc.last_step(), a.step + 1);
    const int end = std::min(last, a.step + kAddedAgentMaxSteps);
    sc.obstacles.push_back(agent_obstacle(net, a, st, next_id++, end, sc.dt_s));
  }
  return sc;
}

namespace {

// Below this speed (m/s) a road user is predicted standing or creeping in a
// straight line: its heading says little about the lane it will take.
constexpr double kLaneFollowMinMps = 0.5;

// The closed loop's state across cycles; run() is the cycle of the header.
class ClosedLoop {
 public:
  ClosedLoop(const Scenario& sc, const RoadNetwork& net, const DriveOptions& o);
  DriveResult run(const std::function<void(const DriveView&)>& on_step);

 private:
  void start_state();
  int step_count() const;
  DriveStep ego_step(int t) const;
  void forecast(int t);
  void predict_known(int t, std::size_t i, const Obstacle::Pose& pose);
  ObstacleForecast& new_forecast(std::size_t i, double length_m, double width_m, double speed_mps);
  void grow_forecasts(std::size_t more);
  std::span<const ObstacleForecast> forecasts() const { return {forecasts_.data(), n_forecasts_}; }
  void note_added_agents(int t);
  void add_vanished_forecast(int t, std::size_t i);
  int collides(int t, const Vec2& pos);
  DriveOutcome classify_collision(int t, std::size_t i, const DriveStep& ds) const;
  bool goal_reached(const DriveStep& ds) const;
  const TrajectoryBatch* plan(DriveStep& ds, int& pick);
  void select_candidate(DriveStep& ds, int& pick);
  bool use_feasible_fallback(DriveStep& ds);
  void brake_along_path();
  void copy_chosen(const TrajectoryBatch& from, int pick);
  void follow(const Vec2& pos, bool replan, const TrajectoryBatch* from);

  const Scenario& sc_;
  const RoadNetwork& net_;
  const DriveOptions& o_;
  const PlanningProblem& pp_;
  const std::size_t first_added_;
  const Route route_;
  EngineConfig cfg_;
  PlannerConfig pc_;
  GridOcclusion eng_;
  std::unique_ptr<SafetyModule> safety_;
  FrenetPlanner planner_;
  Replay replay_;
  GoalApproach approach_;  // a goal region that opens later (goal_stop)
  FrenetState fs_;
  double heading_ = 0;
  int t0_ = 0;
  std::vector<ObstacleForecast> forecasts_;  // a pool: the first n_forecasts_ are this cycle's
  std::size_t n_forecasts_ = 0;
  RoadNetwork::LaneQuery lane_query_;
  std::array<LaneBranch, kMaxPredictionBranches> branches_{};
  std::vector<Observation> truth_;  // every obstacle's true pose at the current step
  std::vector<int> last_seen_;      // per obstacle: the last step it was visible (-1: never)
  std::vector<Observation> last_obs_;
  std::vector<TrajectoryRisk> risks_;
  TrajectoryBatch chosen_;
  DriveResult res_;
  std::vector<FrenetState> plan_frenet_;  // the trajectory being followed
  int plan_age_ = 0;
  int plan_step_ = 0;  // the step being planned from (the goal test's time)
};

EngineConfig mode_config(const DriveOptions& o) {
  EngineConfig cfg = o.cfg;
  if (o.mode == DriveMode::NoTrack || o.mode == DriveMode::FrenetixOcclusion) cfg.tracking = false;
  if (o.mode == DriveMode::FrenetixOcclusion) cfg.safety.max_tracked = 0;
  return cfg;
}

// The planner's configuration for this drive: the risk horizon, the desired
// speed from the problem and the road, and under `strict` every obstacle
// checked as a hard collision.
PlannerConfig planner_config(const DriveOptions& o, const PlanningProblem& pp, const RoadNetwork& net,
                             const Route& route) {
  PlannerConfig pc = o.planner;
  pc.horizon_s = o.cfg.safety.horizon_s;
  pc.desired_speed_mps = desired_speed(pc, pp, net, route.lanes.empty() ? -1 : route.lanes.front());
  if (o.cfg.profile == "strict") pc.hard_check_below_mps = std::numeric_limits<double>::infinity();
  return pc;
}

std::unique_ptr<SafetyModule> safety_for(const DriveOptions& o, const GridOcclusion& eng, const EngineConfig& cfg,
                                         const Scenario& sc, const Route& route) {
  if (o.mode == DriveMode::Omniscient) return nullptr;
  std::unique_ptr<SafetyModule> safety;
  try {
    safety = std::make_unique<SafetyModule>(eng, cfg.safety, sc.dt_s, sc.obstacles.size());
  } catch (const std::invalid_argument& e) {
    throw InputError(sc.file, 0, e.what());
  }
  safety->set_reference(route.reference, route.lanes);
  return safety;
}

ClosedLoop::ClosedLoop(const Scenario& sc, const RoadNetwork& net, const DriveOptions& o)
    : sc_(sc),
      net_(net),
      o_(o),
      pp_(sc.planning_problems.front()),
      first_added_(sc.obstacles.size() - o.agents.size()),
      route_(plan_route(net, pp_, sc.file)),
      cfg_(mode_config(o)),
      pc_(planner_config(o, pp_, net, route_)),
      eng_(net, cfg_, sc.dt_s, sc.file),
      safety_(safety_for(o, eng_, cfg_, sc, route_)),
      planner_(net, route_.reference, route_.lanes, pc_, sc.dt_s),
      replay_(sc, eng_, safety_.get()) {
  if (!o.static_segments.empty()) eng_.set_static_segments(o.static_segments);
  start_state();
  approach_ = goal_approach(pp_, net_, route_.reference);
  planner_.set_goal_test([this](int ahead, const Vec2& p, double heading_rad, double v_mps) {
    const int step = plan_step_ + ahead;
    // The time first: most states the planner asks about are outside it.
    for (const State& g : pp_.goal_states)
      if ((!g.time_step || g.time_step->contains(step)) && goal_state_reached(g, net_, p, heading_rad, v_mps, step))
        return true;
    return false;
  });
  chosen_.resize(1, planner_.steps());
  // Every obstacle's branches (or its one straight line), each with a
  // horizon's room: the pool never grows while driving.
  grow_forecasts(sc.obstacles.size() *
                 static_cast<std::size_t>(std::clamp(o.prediction.max_branches, 1, kMaxPredictionBranches)));
  res_.steps.reserve(static_cast<std::size_t>(step_count()));
  // One risk per feasible candidate: at most every candidate.
  risks_.reserve(static_cast<std::size_t>(std::max(planner_.candidates(), 1)));
  lane_query_ = net_.make_lane_query();
  res_.agent_visible_step.assign(o.agents.size(), -1);
  last_seen_.assign(sc.obstacles.size(), -1);
  last_obs_.assign(sc.obstacles.size(), {});
  res_.agent_visible_s_m.assign(o.agents.size(), 0.0);
  res_.min_velocity_mps = 1e300;
  if (!route_.warning.empty()) res_.warnings.push_back(route_.warning);
}

// The planning problem's initial state in the path's frame.
void ClosedLoop::start_state() {
  if (!pp_.initial_state.position) throw InputError(sc_.file, pp_.line, "planning problem without initial position");
  const Vec2 p0 = *pp_.initial_state.position;
  const Route& r = route_;
  heading_ = pp_.initial_state.orientation_rad ? pp_.initial_state.orientation_rad->mid() : r.reference.heading(0);
  const double v0 = pp_.initial_state.velocity_mps ? pp_.initial_state.velocity_mps->mid() : 0.0;
  const auto f0 = r.reference.project(p0);
  if (!f0) throw InputError(sc_.file, pp_.line, "the initial position is off the reference path");
  fs_.s = f0->s;
  fs_.d = f0->d;
  const double rel = wrap_angle(heading_ - r.reference.heading(f0->s));
  fs_.s_d = v0 * std::cos(rel);
  fs_.d_d = v0 * std::sin(rel);
  t0_ = pp_.initial_state.time_step ? static_cast<int>(pp_.initial_state.time_step->lo) : 0;
}

// Until the scenario's end (or the goal's latest time) inclusive, at most o.steps.
int ClosedLoop::step_count() const {
  // Inclusive: a goal whose time window ends at the last step can be met there.
  int steps = sc_.last_step() > t0_ ? sc_.last_step() - t0_ + 1 : kDefaultSteps;
  for (const State& g : pp_.goal_states)
    if (g.time_step) steps = std::max(steps, static_cast<int>(g.time_step->hi) - t0_ + 1);
  if (o_.steps >= 0) steps = std::min(steps, o_.steps);
  return steps;
}

DriveStep ClosedLoop::ego_step(int t) const {
  DriveStep ds;
  ds.step = t;
  ds.time_s = t * sc_.dt_s;
  ds.s_m = fs_.s;
  const Vec2 pos = route_.reference.point(fs_.s, fs_.d);
  ds.x = pos.x();
  ds.y = pos.y();
  ds.orientation_rad = heading_;
  ds.velocity_mps = std::max(0.0, std::hypot(fs_.s_d, fs_.d_d));
  ds.acceleration_mps2 = fs_.s_dd;
  return ds;
}

// What the planner knows: visible obstacles along their lanes
// (predict_known), omniscient: all, with their true future.
void ClosedLoop::forecast(int t) {
  const std::span<const Observation> obs = replay_.observations();
  n_forecasts_ = 0;
  for (std::size_t i = 0; i < sc_.obstacles.size(); ++i) {
    const Obstacle& ob = sc_.obstacles[i];
    const auto pose = ob.pose_at(t);
    if (!pose) continue;
    const bool known = o_.mode == DriveMode::Omniscient || obs[i].visible;
    if (obs[i].visible) {
      last_seen_[i] = t;
      last_obs_[i] = obs[i];
    }
    if (!known) {
      add_vanished_forecast(t, i);
      continue;
    }
    predict_known(t, i, *pose);
  }
}

// The next forecast of the pool (sized at the start for every obstacle's
// branches, each with a horizon's room: no allocation while driving).
ObstacleForecast& ClosedLoop::new_forecast(std::size_t i, double length_m, double width_m, double speed_mps) {
  if (n_forecasts_ == forecasts_.size()) grow_forecasts(1);
  ObstacleForecast& f = forecasts_[n_forecasts_++];
  f.obstacle = static_cast<int>(i);
  f.length_m = length_m;
  f.width_m = width_m;
  f.speed_mps = speed_mps;
  f.centre.clear();
  f.heading_rad.clear();
  return f;
}

void ClosedLoop::grow_forecasts(std::size_t more) {
  for (std::size_t k = 0; k < more; ++k) {
    ObstacleForecast& f = forecasts_.emplace_back();
    f.centre.reserve(static_cast<std::size_t>(planner_.steps()));
    f.heading_rad.reserve(static_cast<std::size_t>(planner_.steps()));
  }
  planner_.reserve_forecasts(forecasts_.size());
}

// A known obstacle's forecast(s): its true future (omniscient), one per
// lane branch for a road user moving along a lanelet (lane_branches), else
// a straight line at constant velocity.
void ClosedLoop::predict_known(int t, std::size_t i, const Obstacle::Pose& pose) {
  const Obstacle& ob = sc_.obstacles[i];
  const Observation& seen = replay_.observations()[i];
  const double speed = ob.role == ObstacleRole::Dynamic ? std::fabs(pose.velocity_mps) : 0.0;
  const Vec2 offset = seen.position - pose.position;  // centre of a polygon's box
  const int steps = planner_.steps();
  const double v = ob.role == ObstacleRole::Dynamic ? pose.velocity_mps : 0.0;
  int branches = 0;
  if (o_.mode != DriveMode::Omniscient && v > kLaneFollowMinMps && ob.type != ObstacleType::Pedestrian)
    branches = lane_branches(net_, pose.position, pose.orientation_rad, v * (steps - 1) * sc_.dt_s, o_.prediction,
                             branches_, lane_query_);
  for (int b = 0; b < branches; ++b)
    predict_along_branch(net_, branches_[static_cast<std::size_t>(b)], v, sc_.dt_s, steps, offset,
                         new_forecast(i, seen.length_m, seen.width_m, speed));
  if (branches > 0) return;
  ObstacleForecast& f = new_forecast(i, seen.length_m, seen.width_m, speed);
  for (int j = 0; j < steps; ++j) {
    if (o_.mode == DriveMode::Omniscient) {
      const auto pj = ob.pose_at(t + j);
      const auto& use = pj ? *pj : pose;
      f.centre.push_back(use.position + offset);
      f.heading_rad.push_back(use.orientation_rad);
    } else {
      const double dist = v * j * sc_.dt_s;
      f.centre.push_back(seen.position + dist * Vec2(std::cos(pose.orientation_rad), std::sin(pose.orientation_rad)));
      f.heading_rad.push_back(pose.orientation_rad);
    }
  }
}

// An obstacle out of sight (ours, notrack): its last constant-velocity
// prediction, replayed shifted in time, for track_timeout_s after it was last
// seen (the reference replays it into the planner's predictions for 2 s).
void ClosedLoop::add_vanished_forecast(int t, std::size_t i) {
  if (o_.mode != DriveMode::Ours && o_.mode != DriveMode::NoTrack) return;
  const int unseen = last_seen_[i] < 0 ? -1 : t - last_seen_[i];
  if (unseen < 0 || unseen * sc_.dt_s > cfg_.safety.track_timeout_s + 1e-9) return;
  const Observation& last = last_obs_[i];
  if (last.length_m <= 0 || sc_.obstacles[i].role != ObstacleRole::Dynamic) return;
  if (unseen >= planner_.steps()) return;
  ObstacleForecast& f = new_forecast(i, last.length_m, last.width_m, std::fabs(last.velocity_mps));
  const Vec2 dir(std::cos(last.orientation_rad), std::sin(last.orientation_rad));
  for (int j = unseen; j < planner_.steps(); ++j) {
    f.centre.push_back(last.position + last.velocity_mps * j * sc_.dt_s * dir);
    f.heading_rad.push_back(last.orientation_rad);
  }
}

void ClosedLoop::note_added_agents(int t) {
  const std::span<const Observation> obs = replay_.observations();
  for (std::size_t a = 0; a < o_.agents.size(); ++a)
    if (res_.agent_visible_step[a] < 0 && obs[first_added_ + a].visible) {
      res_.agent_visible_step[a] = t;
      res_.agent_visible_s_m[a] = fs_.s;
    }
}

// The first real obstacle (index) the ego box overlaps now (their true
// poses at t, also between the module's steps); -1 for none.
int ClosedLoop::collides(int t, const Vec2& pos) {
  scenario_observations(sc_, t, {}, truth_);
  const std::vector<Observation>& obs = truth_;
  for (std::size_t i = 0; i < sc_.obstacles.size(); ++i) {
    if (!sc_.obstacles[i].pose_at(t) || obs[i].length_m <= 0) continue;
    if (boxes_overlap(pos, heading_, pc_.ego_length_m, pc_.ego_width_m, obs[i].position, obs[i].orientation_rad,
                      obs[i].length_m, obs[i].width_m))
      return static_cast<int>(i);
  }
  return -1;
}

// Whose fault: struck when the ego stands, or when the other's centre is
// behind the ego's and it closes in faster than the ego drives away (hit
// from behind); otherwise the ego ran its front or side into it.
DriveOutcome ClosedLoop::classify_collision(int t, std::size_t i, const DriveStep& ds) const {
  if (ds.velocity_mps < kStandingMps) return DriveOutcome::Struck;
  const Observation& o = truth_[i];
  const Vec2 dir(std::cos(heading_), std::sin(heading_));
  const double along = dir.dot(o.position - Vec2(ds.x, ds.y));
  const auto pose = sc_.obstacles[i].pose_at(t);
  const double v_other = pose && sc_.obstacles[i].role == ObstacleRole::Dynamic ? pose->velocity_mps : 0.0;
  const double closing = v_other * dir.dot(Vec2(std::cos(o.orientation_rad), std::sin(o.orientation_rad)));
  if (along < 0 && closing > ds.velocity_mps) return DriveOutcome::Struck;
  return DriveOutcome::EgoFault;
}

// CommonRoad's rule: some goal state holds entirely now. A goal state with
// neither position nor time asks for the end of the reference path.
bool ClosedLoop::goal_reached(const DriveStep& ds) const {
  const Vec2 p(ds.x, ds.y);
  for (const State& g : pp_.goal_states) {
    if (!goal_state_reached(g, net_, p, heading_, ds.velocity_mps, ds.step)) continue;
    if (has_position(g) || g.time_step || fs_.s >= route_.reference.length() - kPathEndGoalM) return true;
  }
  return pp_.goal_states.empty() && fs_.s >= route_.reference.length() - kPathEndGoalM;
}

// The feasible candidates through the risk check in cost order (baseline:
// the cheapest, whose risk alone is reported; SafetyModule::
// select_in_cost_order rates the others only as far as its pick).
void ClosedLoop::select_candidate(DriveStep& ds, int& pick) {
  const TrajectoryBatch& fb = planner_.feasible();
  pick = 0;
  if (!safety_) return;
  risks_.resize(static_cast<std::size_t>(fb.count));
  if (o_.mode == DriveMode::Baseline) {
    safety_->assess(fb, risks_, 0, 1);
  } else {
    const Selection sel = safety_->select_in_cost_order(fb, risks_);
    pick = sel.index;
    ds.fallback = sel.fallback;
  }
  ds.max_risk = risks_[static_cast<std::size_t>(pick)].max_risk;
}

// Nothing passed the risk check and fallback is "feasible" (the reference):
// the planner's lowest end speed among the kinematically feasible candidates,
// collisions not considered. False when the planner has none.
bool ClosedLoop::use_feasible_fallback(DriveStep& ds) {
  if (!planner_.has_fallback()) return false;
  ds.fallback = true;
  plan_frenet_.assign(static_cast<std::size_t>(planner_.steps()), {});
  for (int j = 0; j < planner_.steps(); ++j) plan_frenet_[static_cast<std::size_t>(j)] = planner_.fallback_frenet(j);
  risks_.resize(1);
  safety_->assess(planner_.fallback_batch(), risks_);
  ds.max_risk = risks_[0].max_risk;
  return true;
}

// Nothing drivable at all: brake along the path at the limit.
void ClosedLoop::brake_along_path() {
  plan_frenet_.assign(static_cast<std::size_t>(planner_.steps()), fs_);
  for (int j = 1; j < planner_.steps(); ++j) {
    FrenetState& n = plan_frenet_[static_cast<std::size_t>(j)];
    const FrenetState& p = plan_frenet_[static_cast<std::size_t>(j - 1)];
    n.s_dd = p.s_d > 0 ? -pc_.max_accel_mps2 : 0.0;
    n.s_d = std::max(0.0, p.s_d + n.s_dd * sc_.dt_s);
    n.s = p.s + 0.5 * (p.s_d + n.s_d) * sc_.dt_s;
    n.d_d = n.d_dd = 0;
  }
}

// A new plan: the chosen candidate, the planner's hardest brake, or a brake
// along the path. Returns the batch the chosen trajectory came from (null
// for the brake along the path), `pick` its index there.
const TrajectoryBatch* ClosedLoop::plan(DriveStep& ds, int& pick) {
  plan_step_ = ds.step;
  planner_.set_stop(goal_stop(approach_, fs_.s, fs_.s_d, ds.step, sc_.dt_s));
  planner_.plan(fs_, forecasts());
  const TrajectoryBatch& fb = planner_.feasible();
  ds.candidates = fb.count + planner_.rejected().count;
  ds.feasible = fb.count;
  const TrajectoryBatch* from = nullptr;
  const auto steps = static_cast<std::size_t>(planner_.steps());
  if (fb.count > 0) select_candidate(ds, pick);
  if (fb.count > 0 && ds.fallback && cfg_.safety.fallback == "feasible" && use_feasible_fallback(ds)) {
    from = &planner_.fallback_batch();
    pick = 0;
  } else if (fb.count > 0) {
    from = &fb;
    plan_frenet_.assign(steps, {});
    for (int j = 0; j < planner_.steps(); ++j) plan_frenet_[static_cast<std::size_t>(j)] = planner_.frenet(pick, j);
  } else if (planner_.has_fallback()) {
    ds.fallback = true;
    from = &planner_.fallback_batch();
    pick = 0;
    plan_frenet_.assign(steps, {});
    for (int j = 0; j < planner_.steps(); ++j) plan_frenet_[static_cast<std::size_t>(j)] = planner_.fallback_frenet(j);
    if (safety_) {
      risks_.resize(1);
      safety_->assess(*from, risks_);
      ds.max_risk = risks_[0].max_risk;
    }
  } else {
    ds.fallback = true;
    brake_along_path();
  }
  if (from) copy_chosen(*from, pick);
  plan_age_ = 0;
  return from;
}

void ClosedLoop::copy_chosen(const TrajectoryBatch& from, int pick) {
  for (int j = 0; j < planner_.steps(); ++j) {
    const std::size_t src = static_cast<std::size_t>(pick) * from.steps + j, dst = static_cast<std::size_t>(j);
    chosen_.x[dst] = from.x[src];
    chosen_.y[dst] = from.y[src];
    chosen_.orientation_rad[dst] = from.orientation_rad[src];
    chosen_.velocity_mps[dst] = from.velocity_mps[src];
  }
}

// Follow the plan one step; the plan ends after replan_every steps.
void ClosedLoop::follow(const Vec2& pos, bool replan, const TrajectoryBatch* from) {
  ++plan_age_;
  const std::size_t next = static_cast<std::size_t>(std::min(plan_age_, planner_.steps() - 1));
  const FrenetState nf = plan_frenet_[next];
  if (from || !replan) {
    const Vec2 np = route_.reference.point(nf.s, nf.d);
    const double moved = (np - pos).norm();
    // A car turns only as it moves: at most max_curvature per metre. (Taken
    // from the displacement alone, the heading of a creeping ego swings with
    // every centimetre sideways, and its box sweeps into what stands beside it.)
    if (moved > 1e-6) {
      const double turn = wrap_angle(std::atan2(np.y() - pos.y(), np.x() - pos.x()) - heading_);
      const double most = pc_.max_curvature_1pm() * moved;
      heading_ = wrap_angle(heading_ + std::clamp(turn, -most, most));
    }
  }
  fs_ = nf;
}

DriveResult ClosedLoop::run(const std::function<void(const DriveView&)>& on_step) {
  const int steps = step_count();
  for (int k = 0; k < steps; ++k) {
    const int t = t0_ + k;
    const auto c0 = std::chrono::steady_clock::now();
    DriveStep ds = ego_step(t);
    const Vec2 pos(ds.x, ds.y);
    replay_.step(t, EgoState{pos, heading_, ds.velocity_mps});  // perception and the safety update
    forecast(t);
    note_added_agents(t);
    const int hit = collides(t, pos);
    ds.collision = hit >= 0;
    // The module ran this step (cadence_steps): a plan that is due is made now.
    const bool replan = plan_frenet_.empty() || (replay_.ran() && plan_age_ >= o_.replan_every);
    int pick = -1;
    const TrajectoryBatch* from = replan ? plan(ds, pick) : nullptr;
    if (!replan && !res_.steps.empty()) {  // following the last plan: its figures still hold
      const DriveStep& last = res_.steps.back();
      ds.max_risk = last.max_risk;
      ds.candidates = last.candidates;
      ds.feasible = last.feasible;
      ds.fallback = last.fallback;
    }
    if (safety_) {
      ds.phantoms = safety_->phantom_count();
      ds.tracked = safety_->tracked_count();
    }
    ds.step_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - c0).count();
    ds.module_ran = replay_.ran();
    res_.steps.push_back(ds);
    res_.min_velocity_mps = std::min(res_.min_velocity_mps, ds.velocity_mps);
    if (on_step)
      on_step(DriveView{o_.mode, sc_, net_, eng_, safety_.get(), planner_, forecasts(), chosen_,
                        replan && from == &planner_.feasible() ? pick : -1, res_.steps.back(),
                        route_.reference.vertices()});
    if (ds.collision) {
      res_.collision = true;
      res_.collision_step = t;
      res_.collision_obstacle = sc_.obstacles[static_cast<std::size_t>(hit)].id;
      res_.outcome = classify_collision(t, static_cast<std::size_t>(hit), ds);
      break;
    }
    if (goal_reached(ds)) {
      res_.goal_reached = true;
      res_.outcome = DriveOutcome::Goal;
      res_.time_to_goal_s = k * sc_.dt_s;
      break;
    }
    follow(pos, replan, from);
  }
  if (res_.steps.empty()) res_.min_velocity_mps = 0;
  return std::move(res_);
}

}  // namespace

DriveResult drive(const Scenario& base, const DriveOptions& o, const std::function<void(const DriveView&)>& on_step) {
  if (base.planning_problems.empty()) throw InputError(base.file, 0, "no planning problem: nothing to drive");
  const RoadNetwork net(base);
  Scenario sc = with_added_agents(base, net, o.agents);
  // A recorded ego among the obstacles would collide at step 0 and hide the road.
  const auto ego = find_ego_obstacle(base, base.planning_problems.front());
  Id ego_id = 0;
  if (ego) {
    ego_id = sc.obstacles[*ego].id;
    sc.obstacles.erase(sc.obstacles.begin() + static_cast<std::ptrdiff_t>(*ego));
  }
  ClosedLoop loop(sc, net, o);
  DriveResult r = loop.run(on_step);
  if (ego) {
    r.ego_obstacle = ego_id;
    r.warnings.insert(r.warnings.begin(), base.file + ": obstacle " + std::to_string(ego_id) +
                                              " stands where the ego starts (the recorded ego): left out");
  }
  return r;
}

}  // namespace umbra
