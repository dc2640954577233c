// The embedding API (docs/api.md): one object per road network that runs a
// grid-engine step and the safety assessment on obstacles the caller supplies
// as boxes in world coordinates, for a vehicle loop or a planner.
//
//   Engine eng(net, cfg, dt_s, max_obstacles);  // sizes every buffer
//   eng.set_reference(path, route_lanes);        // optional: enables phantoms
//   loop: eng.step(t, ego, obstacles)            // visibility, occlusion, phantoms
//         eng.assess(trajectories, risks)        // risk of candidate trajectories
//
// step() and assess() allocate nothing. Their worst case is bounded by the
// configuration: EngineConfig::max_cells / max_columns (cells), max_obstacles
// (occluder edges), SafetyConfig::max_pedestrians + max_vehicles + max_tracked
// (agents), max_predictions_per_agent, horizon_s / dt_s (prediction steps)
// and max_trajectories (the batch). GridOcclusion and SafetyModule stay
// available for callers that need more (other shapes, static occluders).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "umbra/config.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/outlines.hpp"
#include "umbra/road_network.hpp"
#include "umbra/route.hpp"
#include "umbra/safety.hpp"
#include "umbra/scenario.hpp"

namespace umbra {

// A road network from lanelets built in code (bounds in world metres, left
// bound on the left in driving direction; successors and neighbours by id;
// links may be given on one side only). `name` stands for the file in
// messages. Throws InputError for duplicate ids, links to unknown ids, and
// what RoadNetwork rejects (degenerate or absurdly long lanelets).
RoadNetwork road_network_from_lanelets(std::vector<Lanelet> lanelets, const std::string& name = "lanelets");

class Engine {
 public:
  // `net` must outlive the engine. `max_obstacles`: capacity per step; an
  // obstacle's Observation::slot (its identity across steps) must be below
  // it. Throws InputError for a configuration out of range or beyond the
  // cell budgets, std::invalid_argument for a time step that is not
  // positive or safety caps it cannot honour.
  Engine(const RoadNetwork& net, const EngineConfig& cfg, double dt_s, std::size_t max_obstacles);

  // The ego's reference path and the lanes it follows; phantoms are placed
  // only with one. Allocates: call when the route changes, not per step.
  void set_reference(const CurvilinearFrame& path, const std::vector<int>& route_lanes);
  // The same from a planned route (plan_route()).
  void set_reference(const Route& route) { set_reference(route.reference, route.lanes); }

  // One step at time index `step` (the tracking cadence counts steps; use
  // consecutive indices at dt_s). Each obstacle is a box: slot, id, type,
  // is_static, position (centre), orientation, velocity, length, width;
  // `visible` is ignored and computed here. Bicycles occlude only with
  // EngineConfig::bicycles_occlude. Allocation-free. Throws
  // std::length_error for more than max_obstacles obstacles or a slot
  // outside [0, max_obstacles), InputError for an ego state that is not
  // finite. Obstacles with non-finite values are ignored.
  const StepResult& step(int step, const EgoState& ego, std::span<const Observation> obstacles);

  // Of the last step: the obstacles with `visible` set, the result, the
  // agents (phantoms and obstacles out of sight) and their predictions.
  std::span<const Observation> observations() const { return {obs_.data(), obs_count_}; }
  const StepResult& result() const { return result_; }
  std::span<const Agent> agents() const { return safety_.agents(); }
  const Predictions& predictions() const { return safety_.predictions(); }

  // Risk of each trajectory (steps at dt_s from now, step 0 = now) against
  // every prediction of the last step; out.size() >= batch.count. Throws
  // std::length_error beyond SafetyConfig::max_trajectories or
  // kernels::kMaxRiskSteps steps.
  void assess(const TrajectoryBatch& batch, std::span<TrajectoryRisk> out) const { safety_.assess(batch, out); }
  Selection select(const TrajectoryBatch& cost_sorted, std::span<const TrajectoryRisk> risks) const {
    return safety_.select(cost_sorted, risks);
  }

  // Cells after the last step, as flat cell indices into grid().cell_x(),
  // cell_y() (local frame: add grid().origin()), cell_area(). Visible: seen
  // now; occluded: tracked occluded, on the whole road (beyond the sensor
  // range too). `out` is cleared first; allocation-free when its capacity is
  // at least grid().cell_count().
  enum class Cells { Visible, Occluded };
  void cells(Cells which, std::vector<std::uint32_t>& out) const;

  const GridOcclusion& grid() const { return grid_; }
  const SafetyModule& safety() const { return safety_; }
  std::size_t max_obstacles() const { return obs_.size(); }
  double dt_s() const { return dt_s_; }

 private:
  GridOcclusion grid_;
  SafetyModule safety_;
  double dt_s_;
  Outlines occ_, targets_;
  std::vector<Observation> obs_;
  std::size_t obs_count_ = 0;
  StepResult result_;
};

}  // namespace umbra
