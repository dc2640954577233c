// The polygon variant: the method of the published reference implementation
// on exact polygons (GEOS), with its defects fixed. The same interface and
// outputs as GridEngine, so that `umbra run --variant polygon` and
// `umbra compare` can replay both the same way. It is the accuracy yardstick,
// not a real-time engine: a step costs polygon overlays, allocates, and runs
// on the calling thread (one GEOS context per engine).
//
// One step (docs/polygon-variant.md):
//   V = sensor shape (disc or sector) minus the union of every occluder edge's
//       shadow quad (order independent, every vertex of every shape);
//   visible road = road ∩ V; memoryless = (road ∩ disc) − V;
//   tracking per lane chain (successor chains up to polygon_chain_length_m):
//       each occluded component grown by v·dt, clipped to its chain and to the
//       part downstream of its smallest s (walkable chains: both ways), minus
//       V; pieces of at most polygon_min_area_m2 dropped; re-initialised from
//       chain − V when nothing is left;
//   visible obstacles: outline intersects (road buffered by
//       polygon_road_buffer_m) ∩ V.
// Cost per step: overlays of O(road vertices near the sensor + shadow quads +
// tracked vertices) per chain, each O(n log n) in GEOS; no budget beyond
// polygon_max_chains.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "umbra/config.hpp"
#include "umbra/grid_engine.hpp"
#include "umbra/road_network.hpp"

namespace umbra {

// One lane chain of the polygon variant: lanelets from a start through
// successors, and the arc length at which each begins.
struct LaneChain {
  std::vector<int> lanes;
  std::vector<double> s0_m;  // chain arc length at the start of lanes[i]
  double speed_mps = 0;      // the fastest of its lanelets (never under-propagates)
  bool both_ways = false;    // some lanelet is walkable
};

// Lanelets merged from every lanelet without predecessor through its
// successors, one chain per successor path, until a chain is at least
// max_length_m long (the lanelet that crosses it is kept) or ends. Lanelets
// that no such chain reaches (cycles) start chains of their own, in index
// order. Throws InputError when more than max_chains chains arise.
std::vector<LaneChain> lane_chains(const RoadNetwork& net, double max_length_m, std::size_t max_chains,
                                   const std::string& file = "");

// Area of a set, and of its intersection with the engine's visible road.
struct VisibleOverlap {
  double set_m2 = 0;
  double intersection_m2 = 0;
};

class PolygonEngine {
 public:
  // Throws InputError when the configuration is out of range or the lane
  // chains exceed polygon_max_chains. dt_s as for GridEngine.
  PolygonEngine(const RoadNetwork& net, const EngineConfig& cfg, double dt_s, const std::string& file = "");
  ~PolygonEngine();
  PolygonEngine(const PolygonEngine&) = delete;
  PolygonEngine& operator=(const PolygonEngine&) = delete;

  // Static occluder segments (e.g. from an OctoMap), world frame.
  void set_static_segments(const std::vector<std::array<Vec2, 2>>& segments);
  void set_obstacle_capacity(std::size_t n) { visible_obstacle_.assign(n, 0); }

  // One step; occluders and targets in the local frame (to_local(), the same
  // origin as GridEngine: the centre of the network's bounds). Throws
  // InputError for an ego state that is not finite; occluders with a
  // coordinate that is not finite (or beyond 1e9 m) or a circle radius <= 0
  // are ignored, as in GridEngine.
  StepResult step(int step, const EgoState& ego, const Occluders& occ, const Occluders& targets);

  void reset();  // forget tracking history
  Vec2 origin() const { return origin_; }
  Vec2 to_local(const Vec2& p) const { return p - origin_; }
  const std::vector<char>& visible_obstacle() const { return visible_obstacle_; }
  double road_area_m2() const { return road_area_m2_; }
  const EngineConfig& config() const { return cfg_; }
  const std::vector<LaneChain>& chains() const { return chains_; }

  // The last step's visible road and tracked occluded area (whole road), as
  // world-frame rings: each polygon's shell, then its holes. Filled with the
  // even-odd rule they give the area (the polygons do not overlap).
  std::vector<std::vector<Vec2>> visible_rings() const;
  std::vector<std::vector<Vec2>> occluded_rings() const;
  // The union of the given world-frame polygons (each one ring, either
  // orientation; invalid ones are repaired) and its intersection with the last
  // step's visible road: for IoU against another variant.
  VisibleOverlap visible_overlap(const std::vector<std::vector<Vec2>>& world_polygons) const;

 private:
  struct Geos;
  const RoadNetwork& net_;
  EngineConfig cfg_;
  double dt_s_ = 0.1;
  std::string file_;
  Vec2 origin_{0, 0};
  double road_area_m2_ = 0;
  std::vector<LaneChain> chains_;
  std::vector<float> static_seg_;
  std::vector<char> visible_obstacle_;
  bool initialised_ = false;
  std::unique_ptr<Geos> g_;
};

// Occluders of a scenario at a time step for the polygon variant (the same
// local frame as GridEngine, so one Occluders feeds both).
void scenario_occluders(const Scenario& sc, int step, const PolygonEngine& eng, bool bicycles_occlude,
                        Occluders& out, Occluders& targets);
// The same for any local frame centred on `origin` (world - origin).
void scenario_occluders(const Scenario& sc, int step, const Vec2& origin, bool bicycles_occlude, Occluders& out,
                        Occluders& targets);

}  // namespace umbra
