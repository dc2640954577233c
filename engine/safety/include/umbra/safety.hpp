// The safety assessment: obstacles that went out of sight, phantom agents in
// the occluded cells, their predictions, and the collision risk of candidate
// ego trajectories. Runs after GridOcclusion::step() on the same step and reads
// the engine's occluded cells; one direction per step:
//
//   observations + engine state -> tracked obstacles -> phantoms
//   -> predictions (SoA) -> assess(trajectories) -> select()
//
// Everything is sized when the module is built (agent caps, predictions per
// agent, horizon, trajectory budget), so update() and assess() allocate
// nothing. Worst case of update(): O(cells of candidate and walkable lanes +
// candidate lanes * paths + obstacles * lanes) ; of assess(): O(trajectories *
// predictions * horizon), bounded by SafetyConfig::max_trajectories,
// max_agents() * max_predictions_per_agent and horizon_s / dt.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "umbra/grid_occlusion.hpp"
#include "umbra/risk.hpp"
#include "umbra/road_network.hpp"
#include "umbra/scenario.hpp"

namespace umbra {

enum class AgentType : std::uint8_t { Pedestrian, Bicycle, Car, Truck, Bus, Motorcycle };
const char* to_string(AgentType t);
AgentType agent_type_of(ObstacleType t);

// PhantomClass and SafetyConfig (every parameter, with defaults and units)
// live in umbra/config.hpp, so that one YAML file holds them all.

// A phantom or an obstacle out of sight, as the risk sees it.
struct Agent {
  std::uint64_t id = 0;  // phantoms: from lanelet, row, column and type (same place, same id); tracked: obstacle id
  AgentType type = AgentType::Car;
  bool phantom = true;
  Vec2 position{0, 0};  // world, centre
  double orientation_rad = 0, velocity_mps = 0, length_m = 0, width_m = 0;
  int lane = -1;                              // lane index (-1: none)
  double time_to_path_s = 0;                  // phantoms: travel time to the conflict with the reference path
  double unseen_s = 0;                        // tracked: time since last seen
  int first_prediction = 0, predictions = 0;  // range in Predictions
};

// What the caller knows about an obstacle at this step. `slot` identifies it
// across steps (0 <= slot < the capacity given to the module).
struct Observation {
  int slot = 0;
  Id id = 0;
  AgentType type = AgentType::Car;
  bool is_static = false;
  bool is_building = false;  // pedestrians hide behind it only with pedestrians_behind_buildings
  bool visible = false;
  Vec2 position{0, 0};
  double orientation_rad = 0, velocity_mps = 0, length_m = 0, width_m = 0;
};

// drop_tracks_in_view: how far an obstacle last seen as `last` can be from
// its last position after unseen_s (m): |v| t + accel t^2 / 2 plus half its
// diagonal (every part of it lies within this of the last centre).
double track_reach_m(const Observation& last, double unseen_s, double accel_mps2);

class SafetyModule {
 public:
  // `obstacle_slots`: capacity for tracked obstacles (Observation::slot).
  // Throws std::invalid_argument for a config it cannot honour.
  SafetyModule(const GridOcclusion& engine, const SafetyConfig& cfg, double dt_s, std::size_t obstacle_slots);
  ~SafetyModule();

  // The ego's reference path and the lanes it follows. Precomputes the paths
  // of every other lanelet (successors up to route_depth) that cross it, and
  // each cell's position along it. Allocates; call when the route changes.
  void set_reference(const CurvilinearFrame& gamma, const std::vector<int>& route_lanes);

  // After engine.step() for the same step: tracked obstacles, phantoms and
  // their predictions. Allocation-free.
  void update(int step, const EgoState& ego, std::span<const Observation> observations);

  std::span<const Agent> agents() const { return {agents_.data(), agents_.size()}; }
  const Predictions& predictions() const { return pred_; }
  int phantom_count() const { return phantoms_; }
  int tracked_count() const { return tracked_; }
  int horizon_steps() const { return steps_; }
  int max_agents() const;
  // Area of interest of the last update, along the reference path (m).
  double aoi_begin_s() const { return aoi_s0_; }
  double aoi_end_s() const { return aoi_s1_; }

  // Risk of each trajectory against every prediction of the last update
  // (RiskAssessor::assess; not thread-safe: one call at a time).
  void assess(const TrajectoryBatch& batch, std::span<TrajectoryRisk> out) const {
    assessor_->assess(batch, pred_, out);
  }
  // Trajectories first .. first + count - 1 only (RiskAssessor::assess).
  void assess(const TrajectoryBatch& batch, std::span<TrajectoryRisk> out, int first, int count) const {
    assessor_->assess(batch, pred_, out, first, count);
  }
  // select() with the risks computed in cost order only as far as the
  // first trajectory that passes: chunks of 32, doubling (at most about
  // twice the trajectories up to the pick, in few batched calls), every one
  // when none passes (then the fallback), each failing one only until it
  // fails (RiskAssessor::assess_until_failure). The same Selection as
  // assess() then select(); risks[i] is set for the trajectories rated, up
  // to the pick, in full for the pick (complete false for a failing one
  // rated in part). Thresholds from the config.
  Selection select_in_cost_order(const TrajectoryBatch& cost_sorted, std::span<TrajectoryRisk> risks) const;
  // See select_trajectory(); thresholds from the config when negative.
  Selection select(const TrajectoryBatch& cost_sorted, std::span<const TrajectoryRisk> risks, double r_max = -1,
                   double harm_max = -1) const {
    return select_trajectory(cost_sorted, risks, r_max < 0 ? cfg_.r_max : r_max,
                             harm_max < 0 ? cfg_.harm_max : harm_max);
  }

  const SafetyConfig& config() const { return cfg_; }

 private:
  struct Impl;
  // The steps of the constructor and of update(), in safety.cpp, the
  // phantom search in phantom_vehicles.cpp and phantom_pedestrians.cpp
  // (those of set_reference() are Impl's).
  void size_predictions();
  void clear_outputs();
  void track_unseen_obstacles(int step, std::span<const Observation> observations);
  bool gone(const Observation& last, double unseen_s) const;
  void add_tracked_agent(std::size_t slot, double unseen);
  void set_area_of_interest(const EgoState& ego);
  void find_vehicle_candidates(std::span<const Observation> observations);
  void add_region_candidates(int li, int lo, int hi, double reg_area, std::span<const Observation> observations);
  void find_pedestrian_candidates(const EgoState& ego, std::span<const Observation> observations);
  void add_walkable_candidate(int li, std::span<const Observation> observations);
  void add_obstacle_candidate(const Observation& ob, const EgoState& ego, std::span<const Observation> observations);
  void add_turn_candidate(std::span<const Observation> observations);
  void rank_candidates();
  void place_phantoms();
  void place_pedestrian_phantom(Agent a, const Vec2& target);
  void place_vehicle_phantom(Agent a, double orientation_rad, double s, double d);
  template <class Pos>
  void add_prediction(int a, Pos&& pos);

  const GridOcclusion& eng_;
  SafetyConfig cfg_;
  double dt_s_;
  int steps_ = 0;
  std::vector<Agent> agents_;
  Predictions pred_;
  int phantoms_ = 0, tracked_ = 0;
  double aoi_s0_ = 0, aoi_s1_ = 0;
  std::unique_ptr<Impl> impl_;
  std::unique_ptr<RiskAssessor> assessor_;
};

}  // namespace umbra
