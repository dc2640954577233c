// The grid engine: lane-aligned raster grids, ray-cast visibility, occlusion
// tracking. Built once per road network; step() allocates nothing.
//
// One step: occluders at t -> polar depth buffer -> visible cells per lane
// grid -> tracking (dilate along s, exchange between lanes, subtract visible)
// -> union areas. Worst case per step: O(cells + bins + occluder edges * bins
// spanned + links * k * columns + overlap aliases * log lanes), bounded by
// EngineConfig::max_cells / max_columns, the bin count (from range and
// resolution) and the occluder capacity reserved from the scenario.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "umbra/config.hpp"
#include "umbra/kernels/visibility.hpp"
#include "umbra/road_network.hpp"
#include "umbra/scenario.hpp"

namespace umbra {

// One lanelet's grid: rows along s, columns across the lane at fixed fractions
// of its width (so the cells tile the lanelet polygon).
struct LaneGrid {
  int lane = 0;
  int rows = 0, cols = 0, words = 0;  // words: 64-bit words per row
  double ds_m = 0;                    // row length along s
  std::size_t cell0 = 0;              // first cell in the flat cell arrays
  std::size_t word0 = 0;              // first word in the flat bit arrays
  double speed_mps = 0;               // propagation speed
  bool both_ways = false;             // walkable
  std::size_t cells() const { return static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols); }
  std::size_t nwords() const { return static_cast<std::size_t>(rows) * static_cast<std::size_t>(words); }
};

// Occluders at one time step, in the engine's local frame (world - origin).
struct Occluders {
  std::vector<float> seg;      // ax, ay, bx, by per segment
  std::vector<std::int32_t> seg_owner;
  std::vector<float> circ;     // cx, cy, r per circle
  std::vector<std::int32_t> circ_owner;
  void clear() {
    seg.clear();
    seg_owner.clear();
    circ.clear();
    circ_owner.clear();
  }
};

struct EgoState {
  Vec2 position{0, 0};
  double orientation_rad = 0;
  double velocity_mps = 0;
};

struct StepResult {
  int step = 0;
  double visible_area_m2 = 0;
  double occluded_area_m2 = 0;       // inside sensor range
  double occluded_area_all_m2 = 0;   // whole road
  double memoryless_occluded_area_m2 = 0;  // not visible, inside range (the baseline)
  int visible_obstacles = 0;
  double step_us = 0;
};

class GridEngine {
 public:
  // Throws InputError when the configuration is out of range (check_config),
  // or the grids, overlap links, tracking buffers or depth buffer would
  // exceed their budgets (max_cells, max_columns, 2^24 angular bins).
  // dt_s: the scenario's time step (tracking moves fronts by v * dt_s *
  // update_every per update).
  GridEngine(const RoadNetwork& net, const EngineConfig& cfg, double dt_s, const std::string& file = "");
  ~GridEngine();

  // Static occluder segments (e.g. from an OctoMap), world frame.
  void set_static_segments(const std::vector<std::array<Vec2, 2>>& segments);
  // Number of obstacle ids that step() may see (owner ids < n).
  void set_obstacle_capacity(std::size_t n) { visible_obstacle_.assign(n, 0); }

  // One engine step. `occ` holds this step's obstacle occluders (local frame,
  // see to_local()); `targets` the obstacles to test for visibility (may
  // include non-occluding ones), owner ids index `visible_obstacle`.
  // Throws InputError when the ego state is not finite or more than 1e9 m
  // from the map; occluders and targets with a coordinate that is not finite
  // (or beyond 1e9 m) or a circle radius <= 0 are ignored.
  StepResult step(int step, const EgoState& ego, const Occluders& occ, const Occluders& targets);

  void reset();  // forget tracking history
  const std::vector<LaneGrid>& grids() const { return grids_; }
  Vec2 origin() const { return origin_; }
  Vec2 to_local(const Vec2& p) const { return p - origin_; }
  std::size_t cell_count() const { return cx_.size(); }
  // Flat per-cell arrays (local frame) and per-lane bitsets.
  std::span<const float> cell_x() const { return cx_; }
  std::span<const float> cell_y() const { return cy_; }
  std::span<const float> cell_area() const { return area_; }
  std::span<const float> cell_weight() const { return weight_; }
  std::span<const std::uint64_t> visible_bits() const { return visible_; }
  std::span<const std::uint64_t> occluded_bits() const { return occluded_; }
  std::span<const std::uint64_t> valid_bits() const { return valid_; }
  bool visible(const LaneGrid& g, int r, int c) const { return bit(visible_, g, r, c); }
  bool occluded(const LaneGrid& g, int r, int c) const { return bit(occluded_, g, r, c); }
  bool valid(const LaneGrid& g, int r, int c) const { return bit(valid_, g, r, c); }
  // World corners of a cell (for drawing), counter-clockwise.
  std::array<Vec2, 4> cell_corners(const LaneGrid& g, int r, int c) const;
  const std::vector<char>& visible_obstacle() const { return visible_obstacle_; }
  // Road area as the union of lanelets (overlaps counted once).
  double road_area_m2() const;
  const EngineConfig& config() const { return cfg_; }
  const RoadNetwork& network() const { return net_; }
  // After step(): whether the sensor saw a world point (same test as a cell
  // centre). False before the first step.
  bool point_visible(const Vec2& world) const;

 private:
  static bool bit(const std::vector<std::uint64_t>& b, const LaneGrid& g, int r, int c) {
    const std::size_t w = g.word0 + static_cast<std::size_t>(r) * static_cast<std::size_t>(g.words) +
                          static_cast<std::size_t>(c / 64);
    return (b[w] >> (c % 64)) & 1u;
  }
  void propagate(double dt_s);
  struct AreaPair {
    double in_range_m2 = 0, all_m2 = 0;
  };
  // Area of `bits` (a cell counts when it or a cell overlapping it is set),
  // inside the sensor range and, when whole_road, on the whole road (else 0).
  AreaPair effective_sums(const std::vector<std::uint64_t>& bits, bool whole_road = true);

  const RoadNetwork& net_;
  EngineConfig cfg_;
  double dt_s_ = 0.1;
  std::string file_;  // for messages
  Vec2 origin_{0, 0};
  std::vector<LaneGrid> grids_;
  std::vector<float> cx_, cy_, area_, weight_;
  std::vector<double> row_total_;   // per lane row: the sum of its weights
  std::vector<std::size_t> row0_;   // per lane: its first row in row_total_ (and row_circle_ / 3)
  std::vector<float> row_circle_;   // per lane row: centre x, y (local) and radius of its cell centres
  std::vector<std::uint64_t> valid_, visible_, in_range_, occluded_, scratch_, effective_;
  // Overlaps, as bit positions (word * 64 + bit) in the flat bitsets: for k in
  // [alias_begin_[lane], alias_begin_[lane+1]), cell alias_from_[k] of that
  // lane is also covered by cell alias_to_[k] of another lane.
  std::vector<std::uint64_t> alias_from_, alias_to_;
  std::vector<std::size_t> alias_begin_;
  // Tracking state per lane: front remainder (m, in (-ds, 0]) and overflow rows.
  std::vector<double> remainder_;
  std::vector<int> shift_rows_;
  std::vector<std::uint64_t> overflow_fwd_, overflow_bwd_;
  std::vector<std::size_t> overflow0_;
  int max_shift_ = 0;
  // Column maps for flow between lanes: for connection (from, to) and column
  // j of `from`, the columns of `to` it enters, as a bitmask row.
  struct Link {
    int from, to;
    bool backward;  // from's start into to's end (walkable)
    std::size_t mask0;
  };
  std::vector<Link> links_;
  std::vector<std::size_t> links_in_begin_;  // per receiving lane, into links_ (sorted by to)
  std::vector<std::uint64_t> link_masks_;
  std::vector<double> lane_sums_, lane_sums_all_;
  std::vector<float> depth2_;
  kernels::PolarView view_;  // of the last step
  std::vector<std::int32_t> owner_;
  std::vector<float> static_seg_;
  std::vector<char> visible_obstacle_;
  bool initialised_ = false;
  struct Threads;
  std::unique_ptr<Threads> threads_;
};

// Occluders of a scenario at a time step: every obstacle present then, except
// bicycles unless configured, with its exact shape. Writes into `out` (cleared
// first), world -> engine local frame. `targets` gets every present obstacle.
// Owner ids are obstacle indices in the scenario. Allocates only when the
// buffers are smaller than the scenario's largest step (reserve first).
void scenario_occluders(const Scenario& sc, int step, const GridEngine& eng, bool bicycles_occlude,
                        Occluders& out, Occluders& targets);
// Capacity needed by scenario_occluders() for any step.
void reserve_for(const Scenario& sc, Occluders& o);

// Propagation speed of hidden road users on a lanelet (both engines): its
// speed limit when configured and given, else by lanelet type.
double propagation_speed_mps(const Lane& l, const EngineConfig& c);

// Segments (world) as ax, ay, bx, by floats in a local frame (world - origin).
std::vector<float> local_segments(const std::vector<std::array<Vec2, 2>>& segments, const Vec2& origin);

// Static occluders from an OctoMap .bt file: occupied leaves within the height
// band, as the four edges of each leaf's footprint. Throws InputError.
std::vector<std::array<Vec2, 2>> octomap_segments(const std::string& path, double sensor_height_m,
                                                  double band_m);

}  // namespace umbra
