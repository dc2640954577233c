// The polygon variant: the method of the published reference implementation
// on exact polygons (GEOS), with its defects fixed. The same interface and
// outputs as GridOcclusion, so that `umbra run --variant polygon` and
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
#include "umbra/occlusion_model.hpp"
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

// A polygon as GeoJSON holds it: the shell, then its holes; each ring
// closed (first point repeated last).
using PolygonRings = std::vector<std::vector<Vec2>>;

// The union of simple polygons (rings, open or closed) as disjoint
// polygons with holes, exact in GEOS (snap-rounded to 1e-6 m first where
// floating point fails). Invalid rings are repaired. O(n log n) in the
// vertices; allocates.
std::vector<PolygonRings> union_of_polygons(const std::vector<std::vector<Vec2>>& rings);

// Area of a set, and of its intersection with the engine's visible road.
struct VisibleOverlap {
  double set_m2 = 0;
  double intersection_m2 = 0;
};

class PolygonOcclusion final : public OcclusionModel {
 public:
  // Throws InputError when the configuration is out of range or the lane
  // chains exceed polygon_max_chains. dt_s as for GridOcclusion.
  PolygonOcclusion(const RoadNetwork& net, const EngineConfig& cfg, double dt_s, const std::string& file = "");
  ~PolygonOcclusion() override;

  void reset() override;  // forget tracking history
  const char* variant() const override { return "polygon"; }
  double road_area_m2() const override { return road_area_m2_; }
  std::size_t cell_count() const override { return 0; }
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
  friend std::vector<PolygonRings> union_of_polygons(const std::vector<std::vector<Vec2>>& rings);
  // One step's sensor geometry (defined with Geos): the sensor disc and shape,
  // the union of the shadows and what the sensor sees (shape minus shadows).
  struct View;
  // An occluder edge (ax, ay, bx, by), local frame, end points in canonical order.
  using Edge = std::array<double, 4>;
  // An edge, or part of one, whose shadow is one quad.
  struct ShadowPiece {
    Vec2 a, b;
  };
  void compute(int step, const EgoState& ego, const Outlines& occluders, const Outlines& targets,
               StepResult& res) override;
  // Construction, after the lane chains: their speeds, the road polygons, the
  // chain polygons.
  void set_chain_speeds();
  void build_road();
  void build_chain_polygons();
  // Steps of compute(), in order (e: the sensor, local frame; k: its index).
  void sensor_view(std::size_t k, const Outlines& occluders, View& v) const;
  void sensor_shape(const Vec2& e, double orientation_rad, const SensorMount& m, View& v) const;
  std::vector<Edge> occluder_edges(const Vec2& e, const Outlines& occluders, std::size_t k, bool& blind) const;
  void shadow_union(const Vec2& e, const std::vector<Edge>& edges, bool blind, double range_m, View& v) const;
  std::vector<ShadowPiece> shadow_pieces(const Vec2& e, const std::vector<Edge>& edges, double range_m,
                                         double& far) const;
  View union_view(const std::vector<View>& views) const;
  void visible_road(View& v, StepResult& res);
  void track_chains(int step, const View& v, StepResult& res);
  void grow_tracked(std::size_t chain, const View& v);
  void mark_visible_targets(const Vec2& e, const Outlines& targets, const View& v);
  double road_area_m2_ = 0;
  std::vector<LaneChain> chains_;
  std::unique_ptr<Geos> g_;
};

}  // namespace umbra
