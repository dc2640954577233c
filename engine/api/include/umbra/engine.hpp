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
// and max_trajectories (the batch). Static occluders (maps, point clouds,
// a live occupancy grid) are set between steps (set_static_segments,
// set_occupancy_grid). GridOcclusion and SafetyModule stay available for
// callers that need more (other shapes).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "umbra/config.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/occupancy_segments.hpp"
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

  // Static occluders, world frame (octomap_segments(),
  // occupancy_grid_file_segments(), point_cloud_file_segments(), or your
  // own): replace those given here before; the live occupancy grid's
  // segments stay. They cast shadows from the next step on. Allocates
  // O(segments): call at start-up or when the map changes, not per step.
  // Each step then costs O(segments x angular bins each spans) more.
  void set_static_segments(std::vector<std::array<Vec2, 2>> segments);
  // A live occupancy grid (nav_msgs/OccupancyGrid layout and threshold:
  // occupancy_grid_segments(), umbra/occupancy_segments.hpp): its occupied
  // boundary replaces the previous grid's, the segments of
  // set_static_segments() stay. Between steps only. Allocates (a byte a
  // cell of scratch and the segments) and costs O(width x height): fine at
  // a map update's rate (a few hertz for a 1000 x 1000 grid), not in the
  // hot loop at the step rate (docs/benchmarks.md). Throws
  // std::invalid_argument for a grid occupancy_grid_segments() rejects; the
  // engine is unchanged then.
  void set_occupancy_grid(std::span<const std::int8_t> cells, int width, int height, double resolution_m, Vec2 origin,
                          double yaw_rad = 0, int occupied_threshold = 65);
  // Static occluder segments in force: set_static_segments() + the grid's.
  std::size_t static_segment_count() const { return static_.size() + grid_static_.size(); }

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
  std::vector<std::array<Vec2, 2>> static_, grid_static_;  // set_static_segments, set_occupancy_grid
  void push_static_segments();
  StepResult result_;
};

}  // namespace umbra
