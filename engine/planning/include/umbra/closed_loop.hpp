// Closed loop: the Frenet planner drives the ego through a scenario, with or
// without the occlusion module, while the scenario's obstacles (and agents
// added to it) move as given. Used by `umbra drive`, `umbra reproduce` and
// the tests. One cycle (docs/design.md, "The closed loop"):
//
//   ego state -> Replay::step (outlines, grid step, observations, safety
//   update) -> forecasts of the known obstacles -> collision check ->
//   plan (candidates) -> risk check and selection -> follow one step
#pragma once

#include <array>
#include <functional>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "umbra/config.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/planner.hpp"
#include "umbra/prediction.hpp"
#include "umbra/road_network.hpp"
#include "umbra/safety.hpp"
#include "umbra/scenario.hpp"

namespace umbra {

enum class DriveMode {
  Ours,        // tracking, phantoms, risk check
  NoTrack,     // phantoms from the memoryless occlusion, risk check
  Baseline,    // no occlusion module: the cheapest collision-free candidate
  Omniscient,  // sees every obstacle and its true future, no phantoms
  // The paper's predecessor (Frenetix-Occlusion) as the paper describes it:
  // phantoms from what is not visible now, no occlusion tracking and no
  // obstacles tracked out of sight.
  FrenetixOcclusion,
};
const char* to_string(DriveMode m);

// An agent added to the scenario: it appears at `step` at (x, y) and moves
// along the lanelet it stands on (then its straightest successors) at
// constant speed; orientation by default that lanelet's direction.
struct AddedAgent {
  ObstacleType type = ObstacleType::Bicycle;
  Vec2 position{0, 0};
  double velocity_mps = 0;
  int step = 0;
  std::optional<double> orientation_rad;
};

struct DriveOptions {
  DriveMode mode = DriveMode::Ours;
  int steps = -1;        // at most this many steps (-1: until the goal or the scenario's end)
  int replan_every = 1;  // replanning interval in steps
  std::vector<AddedAgent> agents;
  EngineConfig cfg;  // engine and safety (r_max in cfg.safety)
  PlannerConfig planner;
  // How visible road users are predicted (lanes, or straight lines).
  LanePredictionConfig prediction;
  // Static occluders (world frame: an OctoMap, an occupancy grid, a map's
  // buildings), as OcclusionModel::set_static_segments takes them.
  std::vector<std::array<Vec2, 2>> static_segments;
};

struct DriveStep {
  int step = 0;
  double time_s = 0, s_m = 0, x = 0, y = 0, orientation_rad = 0, velocity_mps = 0, acceleration_mps2 = 0;
  double max_risk = 0;  // risk of the driven trajectory (0 in omniscient mode)
  int phantoms = 0, tracked = 0;
  bool collision = false;
  int candidates = 0, feasible = 0;
  bool fallback = false;   // nothing passed: the lowest end speed (or the hardest brake)
  double step_us = 0;      // engine + safety + planning + risk of this cycle
  bool module_ran = true;  // the occlusion module ran this step (every cadence_steps-th)
};

// How a drive ended. A run stops at the first collision of either kind;
// success is Goal (reached without any collision).
enum class DriveOutcome {
  Goal,      // the goal's position, time, velocity and orientation held at one step
  EgoFault,  // the ego, moving, ran its front or side into another
  Struck,    // the ego was hit while standing, or from behind, by traffic that does not react
  Timeout,   // neither by the scenario's end (or the goal's latest time)
};
const char* to_string(DriveOutcome o);

struct DriveResult {
  std::vector<DriveStep> steps;
  DriveOutcome outcome = DriveOutcome::Timeout;
  bool collision = false;
  int collision_step = -1;
  Id collision_obstacle = 0;   // the obstacle hit (0: none)
  double time_to_goal_s = -1;  // from the initial state (-1: goal not reached)
  // An obstacle recorded where the ego starts (find_ego_obstacle), left out of
  // the occluders and collision checks (0: none).
  Id ego_obstacle = 0;
  std::vector<std::string> warnings;  // e.g. the ego obstacle, a route that misses the goal
  double min_velocity_mps = 0;
  bool goal_reached = false;
  // Per added agent: the first step at which the ego sees it (-1: never), and the ego's s then.
  std::vector<int> agent_visible_step;
  std::vector<double> agent_visible_s_m;
};

// What a step callback may look at (frames).
struct DriveView {
  DriveMode mode;
  const Scenario& sc;
  const RoadNetwork& net;
  const GridOcclusion& eng;
  const SafetyModule* safety;  // null in omniscient mode
  const FrenetPlanner& planner;
  std::span<const ObstacleForecast> forecasts;  // what the planner was told about the obstacles this step
  const TrajectoryBatch& chosen;                // one trajectory
  int chosen_index;  // into planner.feasible(); the ones before it failed the risk check (-1: none)
  const DriveStep& step;
  const std::vector<Vec2>& route;
};

// An added agent that stands on no lanelet: a mistake in the caller's agent
// list (umbra drive's --add-agent: a usage error, exit 1), told apart from
// other misuse.
struct AgentPlacementError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

// Drives the first planning problem of `sc` with o.agents added. Throws
// InputError for a scenario it cannot drive (no planning problem, no route,
// a configuration the safety module cannot honour; messages name sc.file),
// AgentPlacementError for an added agent on no lanelet.
DriveResult drive(const Scenario& sc, const DriveOptions& o, const std::function<void(const DriveView&)>& on_step = {});

// The obstacle that is the ego itself in a recorded scenario: a dynamic
// obstacle, not a pedestrian, whose pose at the initial time lies within
// kEgoObstacleDistanceM of the initial position with heading within
// kEgoObstacleHeadingRad (the nearest of several). Nullopt when none does or
// the problem has no initial position.
inline constexpr double kEgoObstacleDistanceM = 0.5;
inline constexpr double kEgoObstacleHeadingRad = 0.35;  // 20 degrees
std::optional<std::size_t> find_ego_obstacle(const Scenario& sc, const PlanningProblem& pp);

// Whether `goal` holds for the ego at (position, orientation, velocity) at
// time step `step` (CommonRoad's rules: every field the goal state gives
// must hold: position in one of its shapes or lanelets, time, velocity and
// orientation within their intervals). A goal without a position holds
// anywhere.
bool goal_state_reached(const State& goal, const RoadNetwork& net, const Vec2& position, double orientation_rad,
                        double velocity_mps, int step);

// The desired speed the planner aims at (PlannerConfig::desired_speed_mps
// when positive, else the goal's velocity interval midpoint, else the start
// lane's speed limit, else urban_speed_mps).
double desired_speed(const PlannerConfig& pc, const PlanningProblem& pp, const RoadNetwork& net, int start_lane);

// A goal that opens later: where the reference path runs through the goal
// region ([s_in_m, s_out_m], the path's centre line inside the position) and
// from which step (first_step). Valid only for a goal state with both a
// position and a time interval that the path meets.
struct GoalApproach {
  bool valid = false;
  double s_in_m = 0, s_out_m = 0;
  int first_step = 0, last_step = 0;     // the goal's time interval
  std::optional<Interval> velocity_mps;  // the goal's velocity interval, if any
};
// The first goal state with a position and a time interval the path meets.
GoalApproach goal_approach(const PlanningProblem& pp, const RoadNetwork& net, const CurvilinearFrame& reference);

// The hold point: this fraction of the way through the region along the path.
inline constexpr double kGoalHoldFraction = 0.5;

// Where the planner should stop at step `step` (dt_s per step) with the ego
// at arc length s_m: CommonRoad's goal asks to be in the region at a step
// inside the interval, so an ego before the interval opens aims at the hold
// point (mid-region), and stops and waits there when early (PlannerStop).
// Its speed floor is the end speed from which a steady speed change still
// enters the region (kGoalEntryMarginM past its start) as the interval opens
// (2 D / T - v, at least D / T; a floor from the hold point would run late
// by half the region), at least the goal's lower velocity bound (standing
// would miss a goal with a velocity interval). Once the interval has opened
// the floor aims at its last step instead (an ego slowed by the risk check
// must still arrive before the goal closes; a floor that vanished at the
// opening left USA_Lanker-1_1 0.8 m short at its last step). Inactive after
// the interval, past the region, or without a valid approach.
PlannerStop goal_stop(const GoalApproach& g, double s_m, double v_mps, int step, double dt_s);

// How far into the goal region (along the path) a late ego aims to be when
// the time interval opens: the centre must lie inside, with some slack for
// the plan's tracking error.
inline constexpr double kGoalEntryMarginM = 1.0;

// The floor's cap below a goal's upper velocity bound, as a fraction of the
// velocity interval: the speed the ego reaches overshoots its aim a little.
inline constexpr double kGoalSpeedHeadroom = 0.25;

// The scenario with the added agents appended as dynamic obstacles. Throws
// AgentPlacementError for an agent that stands on no lanelet (in its
// orientation, when given).
Scenario with_added_agents(Scenario sc, const RoadNetwork& net, const std::vector<AddedAgent>& agents);

}  // namespace umbra
