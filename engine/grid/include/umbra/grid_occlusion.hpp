// The grid occlusion model (the default, docs/design.md): lane-aligned raster
// grids, ray-cast visibility, occlusion tracking. Built once per road
// network; step() allocates nothing.
//
// One step: occluders at t -> a polar depth buffer per sensor -> visible
// cells per lane grid (the union over the sensors) -> tracking (disc model:
// budgets swept through each lane, passed over joins; along_s: dilate along
// s, exchange between lanes; then inflow, subtract visible) -> union areas.
// Worst case per step: O(sensors * (cells + bins + occluder edges * bins
// spanned) + cells * 9 + rounds * (join pairs + cells) +
// overlap aliases * log lanes), bounded by EngineConfig::max_cells /
// max_columns (cells and join pairs), the bin count (from range and
// resolution), the occluder capacity reserved from the scenario, and the
// rounds (ceil(v_max * dt / shortest lanelet) + 2, at most lanes + 1).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "umbra/config.hpp"
#include "umbra/kernels/visibility.hpp"
#include "umbra/occlusion_model.hpp"
#include "umbra/road_network.hpp"
#include "umbra/scenario.hpp"

namespace umbra {
namespace kernels {
struct ReachSweep;  // umbra/kernels/reach.hpp
}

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

class GridOcclusion final : public OcclusionModel {
 public:
  // Throws InputError when the configuration is out of range (check_config),
  // or the grids, overlap links, tracking buffers or depth buffers would
  // exceed their budgets (max_cells, max_columns, 2^24 angular bins for all
  // sensors together).
  // dt_s: the scenario's time step (tracking moves fronts by v * dt_s *
  // update_every per update).
  GridOcclusion(const RoadNetwork& net, const EngineConfig& cfg, double dt_s, const std::string& file = "");
  ~GridOcclusion() override;

  void reset() override;  // forget tracking history
  const char* variant() const override { return "grid"; }
  std::size_t cell_count() const override { return cx_.size(); }
  // Road area as the union of lanelets (overlaps counted once).
  double road_area_m2() const override;
  const std::vector<LaneGrid>& grids() const { return grids_; }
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
  // After step(): whether some sensor saw a world point (same test as a cell
  // centre). False before the first step. O(sensors).
  bool point_visible(const Vec2& world) const;
  // After step(): whether one sensor saw every point of the disc (world
  // centre, radius in m; kernels::circle_in_view). False before the first
  // step. O(sensors x bins the disc spans).
  bool disc_in_view(const Vec2& world, double radius_m) const;

 private:
  // Visibility, tracking, areas and visible targets (step() checks and times).
  void compute(int step, const EgoState& ego, const Outlines& occluders, const Outlines& targets,
               StepResult& res) override;
  static bool bit(const std::vector<std::uint64_t>& b, const LaneGrid& g, int r, int c) {
    const std::size_t w =
        g.word0 + static_cast<std::size_t>(r) * static_cast<std::size_t>(g.words) + static_cast<std::size_t>(c / 64);
    return (b[w] >> (c % 64)) & 1u;
  }

  // Construction phases, in order (each checks its budget before it allocates).
  struct GridTotals {
    std::size_t cells = 0, words = 0;
  };
  struct Alias {
    std::uint64_t from, to;  // bit positions (word * 64 + bit) in the flat bitsets
  };
  void check_bin_budget() const;
  GridTotals size_grids();
  void size_cell_arrays(const GridTotals& n);
  void fill_cells();
  static std::array<Vec2, 4> corners_between(const LaneGrid& g, const LaneFrame::Rung& lo, const LaneFrame::Rung& hi,
                                             int c);
  void build_overlap_aliases();
  std::vector<std::vector<int>> overlap_candidates() const;
  std::vector<std::vector<Alias>> overlap_pairs(const std::vector<std::vector<int>>& cand);
  enum class Cover : std::uint8_t;
  bool row_aliases(std::size_t gi, int gr, const std::vector<int>& cand, std::vector<Cover>& cover,
                   std::vector<std::size_t>& hint, std::vector<Alias>& pairs, std::atomic<std::size_t>& nalias);
  void build_row_totals();
  void build_links();
  void add_link(const LaneGrid& g, int to, bool backward);
  void size_tracking_buffers(std::size_t words);
  void size_depth_buffer();
  void build_reach();  // 10. the disc model: chamfer factors, join pairs, inboxes (grid_reach.cpp)
  float chamfer_factor(const LaneGrid& g, int row, std::vector<double>& keys) const;
  void row_stencil(const LaneGrid& g, int row, int dir, float cost_per_m, float* out) const;
  float* stencil_at(std::size_t lane, int row, int dir);
  void add_join_pairs(std::size_t link);

  // Steps of compute(), in order; none allocates.
  bool parallel() const;  // whether per-lane loops run on the worker threads
  void build_depth_buffer(std::size_t sensor, const Outlines& occluders);
  std::span<float> depth_of(std::size_t sensor) {
    return {depth2_.data() + depth0_[sensor], depth0_[sensor + 1] - depth0_[sensor]};
  }
  std::span<const float> depth_of(std::size_t sensor) const {
    return {depth2_.data() + depth0_[sensor], depth0_[sensor + 1] - depth0_[sensor]};
  }
  void visible_cells();
  struct RowSpan {
    int lo, hi;  // empty when hi < lo
  };
  RowSpan rows_in_reach(std::size_t lane, const kernels::PolarView& v) const;
  void lane_visible_cells(std::size_t lane);
  void lane_sensor_cells(std::size_t lane, std::size_t sensor, std::uint64_t* vis, std::uint64_t* inr);
  void update_tracking(int step);  // grid_tracking.cpp
  void init_from_not_visible();
  void add_inflow();
  void reinit_empty();
  void drop_small_pieces();  // cfg_.min_area_m2
  double flood_piece(std::size_t start, std::size_t& end);
  void push_if_occluded(std::size_t lane, int r, int c, std::size_t& end);
  struct CellRef {
    std::size_t lane;
    int r, c;
  };
  CellRef cell_ref(std::size_t cell) const;
  void propagate(double dt_s);  // the along_s model
  void take_in_overflow(std::size_t lane);
  // The disc model (grid_reach.cpp): budgets per cell, see kernels/reach.hpp.
  void reach_init();
  void reach_update(double dt_s);
  int reach_rounds(double dt_s) const;
  void reach_sweep(std::size_t lane, int dir, float add_s, bool from_entry);
  void sweep_of(std::size_t lane, int dir, float add_s, bool from_entry, kernels::ReachSweep& out);
  void reach_sweep_whole(std::size_t a, std::size_t b);
  void pair_sweeps();
  void build_lane_costs();
  bool reach_exchange();
  void reach_finish(std::size_t lane);
  struct AreaPair {
    double in_range_m2 = 0, all_m2 = 0;
  };
  void sum_areas(StepResult& res);
  // Area of `bits` (a cell counts when it or a cell overlapping it is set),
  // inside the sensor range and, when whole_road, on the whole road (else 0).
  AreaPair effective_sums(const std::vector<std::uint64_t>& bits, bool whole_road = true);
  void mark_visible_targets(const Outlines& targets);

  std::vector<LaneGrid> grids_;
  std::vector<float> cx_, cy_, area_, weight_;
  std::vector<double> row_total_;  // per lane row: the sum of its weights
  std::vector<std::size_t> row0_;  // per lane: its first row in row_total_ (and row_circle_ / 3)
  std::vector<float> row_circle_;  // per lane row: centre x, y (local) and radius of its cell centres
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
  // Disc model state: per cell its budget (s), per row its kind; per lane
  // its cost per metre (chamfer factor / speed), floor and inboxes (entry
  // rows received over joins); per link its column pairs.
  bool disc_ = true;
  std::vector<float> reach_, inbox_;
  std::vector<std::uint8_t> kind_;  // kernels::RowKind per lane row (indexed like row_total_)
  // Set by the finish, cleared by an update's forward sweeps: a full row
  // then holds 0 in every cell, but its budgets in memory may still be the
  // last update's top (the finish does not rewrite them: every reader of a
  // full row caps at 0 or overwrites it first; add_inflow and
  // drop_small_pieces write 0 there before they change it).
  bool full_stale_ = false;
  struct ReachLane {
    float cost_per_m = 0, floor_s = 0, mark_s = 0;  // cheapest row's cost (s/m), floor and mark margin (s)
    bool open_start = false, open_end = false;      // inflow ends
    std::size_t inbox0 = 0;                         // start row, then end row (cols each)
    std::uint8_t pending = 0;                       // 1: entry at the start rose, 2: at the end
  };
  std::vector<ReachLane> reach_lanes_;
  // The whole sweeps' work items: two lanes that kernels::reach_sweep_pair
  // interleaves, or one lane (second kNoLane).
  static constexpr std::size_t kNoLane = static_cast<std::size_t>(-1);
  std::vector<std::pair<std::size_t, std::size_t>> sweep_items_;
  // Per lane row and sweep direction (forward, backward): the stencil steps'
  // costs (s) into its cells, affine in the column, and the lateral step's.
  std::vector<float> row_stencil_;
  // min_area_m2 > 0: the pieces' flood fill (sized once, cells each) and the
  // links out of each lane (indices into links_, grouped by sender).
  std::vector<std::uint32_t> piece_queue_;
  std::vector<std::uint8_t> piece_seen_;
  std::vector<std::size_t> links_out_begin_, links_out_;
  std::vector<std::size_t> pair_begin_;  // per link (links_ order), into the pair arrays; one more at the end
  std::vector<std::int32_t> pair_from_, pair_to_;
  std::vector<float> pair_cost_s_;
  double vmax_mps_ = 0, min_lanelet_m_ = 0;  // for the rounds of join exchanges an update needs
  int last_update_step_ = 0;                 // step of the last update (or initialisation)
  float top_s_ = 0;                          // during an update: the largest budget (the update's dt)
  // Per sensor k: its depth buffer (and owners) in [depth0_[k], depth0_[k+1])
  // and its polar view of the last step (bins 0 before the first).
  std::vector<float> depth2_;
  std::vector<std::size_t> depth0_;
  std::vector<kernels::PolarView> views_;
  std::vector<std::int32_t> owner_;
  // With several sensors: one sensor's visible and in-range bits before they
  // are ORed into visible_ and in_range_ (flat, like them).
  std::vector<std::uint64_t> sensor_visible_, sensor_in_range_;
  struct Threads;
  std::unique_ptr<Threads> threads_;
};

}  // namespace umbra
