// A scenario replayed through an occlusion model, one step at a time: the
// pipeline that umbra run, compare, drive, the soak test, the step
// benchmarks, the scenario fuzzer and the Python module's Replay share. Data flows one way per step:
//
//   scenario at t -> outlines (occluders, targets) -> model.step()
//   -> observations (boxes, visibility) -> safety.update()   [optional]
//
// Every buffer is sized from the scenario when the replay is built, so
// step() allocates nothing (beyond what the model does: the polygon variant
// allocates). Worst case of step(): the model's, plus O(obstacles * edges)
// for the outlines and the safety module's update().
#pragma once

#include <span>
#include <vector>

#include "umbra/occlusion_model.hpp"
#include "umbra/outlines.hpp"
#include "umbra/safety.hpp"
#include "umbra/scenario.hpp"

namespace umbra {

// Capacity scenario_occluders() needs for any step of the scenario.
void reserve_for(const Scenario& sc, Outlines& o);
// The scenario's obstacles present at `step`, each primitive in its world
// pose (CommonRoad: obstacle shapes are relative to the state), in the local
// frame centred on `origin`; owner = obstacle index. `targets` gets every
// present obstacle, `out` those that occlude (bicycles only when
// bicycles_occlude). Both are cleared first; allocation-free after
// reserve_for().
void scenario_occluders(const Scenario& sc, int step, const Vec2& origin, bool bicycles_occlude, Outlines& out,
                        Outlines& targets);
// The same in a model's frame, with its EngineConfig::bicycles_occlude.
void scenario_occluders(const Scenario& sc, int step, const OcclusionModel& model, Outlines& out, Outlines& targets);
// What the safety module is told about each obstacle at `step` (slot =
// obstacle index): its box (obstacle_box(): shape offsets applied), velocity
// and whether `visible_obstacle` (of the model's last step) saw it. Obstacles
// absent at `step` get visible = false. `out` is resized to the obstacle
// count once.
void scenario_observations(const Scenario& sc, int step, const std::vector<char>& visible_obstacle,
                           std::vector<Observation>& out);

class Replay {
 public:
  // `sc`, `model` and `safety` must outlive the replay; `safety` (may be
  // null) must have been built on `model` (a GridOcclusion) with at least
  // sc.obstacles.size() slots. Sets the model's obstacle capacity.
  Replay(const Scenario& sc, OcclusionModel& model, SafetyModule* safety = nullptr);

  // One step at scenario time step `t` with the ego's state: outlines at t,
  // the model's step, the observations and (with a safety module) its
  // update. With the model's cadence_steps K > 1 this runs only every K-th
  // step from the first one given; in between it returns the last result and
  // ran() is false. Throws what the model throws (InputError for a bad ego state).
  const StepResult& step(int t, const EgoState& ego);
  bool ran() const { return ran_; }  // whether the last step() ran the module

  // Of the last step:
  const StepResult& result() const { return result_; }
  std::span<const Observation> observations() const { return observations_; }
  const Outlines& occluders() const { return occluders_; }
  const Outlines& targets() const { return targets_; }
  double safety_us() const { return safety_us_; }  // time in safety.update()

  const Scenario& scenario() const { return sc_; }
  OcclusionModel& model() { return model_; }
  const OcclusionModel& model() const { return model_; }
  SafetyModule* safety() { return safety_; }
  const SafetyModule* safety() const { return safety_; }

 private:
  const Scenario& sc_;
  OcclusionModel& model_;
  SafetyModule* safety_;
  Outlines occluders_, targets_;
  std::vector<Observation> observations_;
  bool ran_ = false;
  int first_step_ = -1;  // the first step given: the cadence counts from it
  StepResult result_;
  double safety_us_ = 0;
};

}  // namespace umbra
