#include "umbra/replay.hpp"

#include <chrono>

#include "umbra/geometry.hpp"

namespace umbra {

void scenario_observations(const Scenario& sc, int step, const std::vector<char>& visible_obstacle,
                           std::vector<Observation>& out) {
  if (out.size() != sc.obstacles.size()) out.resize(sc.obstacles.size());
  for (std::size_t k = 0; k < sc.obstacles.size(); ++k) {
    const Obstacle& o = sc.obstacles[k];
    Observation& ob = out[k];
    ob.slot = static_cast<int>(k);
    ob.id = o.id;
    ob.type = agent_type_of(o.type);
    ob.is_static = o.role != ObstacleRole::Dynamic;
    ob.is_building = o.type == ObstacleType::Building;
    const auto pose = o.pose_at(step);
    ob.visible = pose && k < visible_obstacle.size() && visible_obstacle[k];
    ob.length_m = ob.width_m = 0;
    if (!pose) continue;
    ob.position = pose->position;
    ob.orientation_rad = pose->orientation_rad;
    ob.velocity_mps = pose->velocity_mps;
    if (const auto box = obstacle_box(o.shape, pose->position, pose->orientation_rad)) {
      ob.position = box->centre;
      ob.orientation_rad = box->heading_rad;
      ob.length_m = box->length_m;
      ob.width_m = box->width_m;
    }
  }
}

Replay::Replay(const Scenario& sc, OcclusionModel& model, SafetyModule* safety)
    : sc_(sc), model_(model), safety_(safety) {
  model_.set_obstacle_capacity(sc.obstacles.size());
  reserve_for(sc, occluders_);
  reserve_for(sc, targets_);
  observations_.resize(sc.obstacles.size());
}

const StepResult& Replay::step(int t, const EgoState& ego) {
  const int cadence = model_.config().cadence_steps;
  if (first_step_ < 0) first_step_ = t;
  ran_ = cadence <= 1 || (t - first_step_) % cadence == 0;
  if (!ran_) return result_;
  scenario_occluders(sc_, t, model_, occluders_, targets_);
  result_ = model_.step(t, ego, occluders_, targets_);
  scenario_observations(sc_, t, model_.visible_obstacle(), observations_);
  safety_us_ = 0;
  if (safety_) {
    const auto t0 = std::chrono::steady_clock::now();
    safety_->update(t, ego, observations_);
    safety_us_ = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  }
  return result_;
}

}  // namespace umbra
