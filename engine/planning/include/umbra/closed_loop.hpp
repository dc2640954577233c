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
#include <stdexcept>
#include <string>
#include <vector>

#include "umbra/config.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/planner.hpp"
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

struct DriveResult {
  std::vector<DriveStep> steps;
  bool collision = false;
  int collision_step = -1;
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
  const std::vector<ObstacleForecast>& forecasts;  // what the planner was told about the obstacles this step
  const TrajectoryBatch& chosen;                   // one trajectory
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

// The scenario with the added agents appended as dynamic obstacles. Throws
// AgentPlacementError for an agent that stands on no lanelet (in its
// orientation, when given).
Scenario with_added_agents(Scenario sc, const RoadNetwork& net, const std::vector<AddedAgent>& agents);

}  // namespace umbra
