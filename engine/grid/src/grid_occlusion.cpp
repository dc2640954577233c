#include "umbra/grid_occlusion.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

#include "grid_threads.hpp"
#include "umbra/error.hpp"
#include "umbra/kernels/bitgrid.hpp"
#include "umbra/kernels/visibility.hpp"

namespace umbra {
namespace {
using u64 = std::uint64_t;
constexpr int kBitsPerWord = 64;
// Below this total of cells a step runs on the calling thread: spawning tasks
// costs more than it saves.
constexpr std::size_t kParallelCellThreshold = 20'000;
// Added to a row's radius in the range test, so float rounding never drops a
// cell whose centre is just inside the sensor range.
constexpr float kRowReachSlackM = 0.01f;
// Phase 5b: how far beyond the rounding of a row's centres off their rung
// a polygon edge must stay for one containment test to answer for the row.
constexpr double kRowSideSlackM = 1e-4;
// Most angular bins of the depth buffer (8 bytes each with the owner ids):
// range / resolution beyond this is a configuration error, not a scenario.
constexpr double kMaxBins = 1 << 24;

// A cell as a bit position in the flat bitsets (word * 64 + bit), so a step
// reads aliases without any lookup.
std::uint64_t bit_index(const LaneGrid& g, int r, int c) {
  return static_cast<std::uint64_t>(g.word0 + static_cast<std::size_t>(r) * g.words + c / 64) * 64 +
         static_cast<std::uint64_t>(c % 64);
}

InputError overlap_over_budget(const std::string& file, std::size_t max_cells, const char* what) {
  return InputError(file, 0,
                    std::string("the overlapping lanelets need more than ") + std::to_string(max_cells) + " " + what +
                        " (the max_cells budget)");
}
}  // namespace

// Built in phases, each sizing or filling what step() reads; every budget is
// checked before the allocation it guards.
GridOcclusion::GridOcclusion(const RoadNetwork& net, const EngineConfig& cfg, double dt_s, const std::string& file)
    : OcclusionModel(net, cfg, dt_s, file) {
  threads_ = std::make_unique<Threads>(cfg.threads);
  check_bin_budget();                 // 1. depth buffer within kMaxBins
  const GridTotals n = size_grids();  // 2. rows, columns and offsets per lane (max_cells, max_columns)
  size_cell_arrays(n);                // 3. flat per-cell arrays and bitsets
  fill_cells();                       // 4. cell centres, areas, validity
  build_overlap_aliases();            // 5. overlap weights and aliases (max_cells)
  build_row_totals();                 // 6. row weight totals and row circles
  build_links();                      // 7. column maps for flow between lanes
  size_tracking_buffers(n.words);     // 8. overflow rows for the largest shift (max_cells)
  size_depth_buffer();                // 9. polar depth buffer and its owners
  build_reach();                      // 10. disc model: chamfer factors, join pairs (max_cells)
}

// Phase 1: each sensor's depth buffer size follows from its range and the
// resolution (see design.md): check it, in double, before it is converted or
// allocated. The limit holds for all sensors together, so several sensors
// need no more memory than one could.
void GridOcclusion::check_bin_budget() const {
  double total = 0;
  for (const SensorMount& m : sensors_) {
    const double bins = std::max(64.0, std::ceil(8.0 * m.range_m / (0.5 * cfg_.resolution_m)));
    total += bins;
    if (total > kMaxBins)
      throw InputError(
          file_, 0,
          "sensor range " + std::to_string(m.range_m) + " m at resolution " + std::to_string(cfg_.resolution_m) +
              " m needs " + std::to_string(static_cast<long long>(bins)) + " angular bins" +
              (sensors_.size() > 1 ? " (all sensors together " + std::to_string(static_cast<long long>(total)) + ")"
                                   : std::string()) +
              ", beyond the limit of " + std::to_string(static_cast<long long>(kMaxBins)));
  }
}

// Phase 2: size every grid first, so the budget check happens before any big
// allocation.
GridOcclusion::GridTotals GridOcclusion::size_grids() {
  const double res = cfg_.resolution_m;
  std::size_t cells = 0, words = 0;
  for (const Lane& l : net_.lanes()) {
    LaneGrid g;
    g.lane = l.index;
    // In double first: a long lane at a fine resolution must reach the budget
    // check below, not overflow an int.
    const double rows = std::ceil(l.length() / res);
    if (!(rows <= std::min(static_cast<double>(cfg_.max_cells), 1e9)))
      throw InputError(file_, 0,
                       "lanelet " + std::to_string(l.id) + " alone needs more than " + std::to_string(cfg_.max_cells) +
                           " cells at " + std::to_string(res) +
                           " m (the max_cells budget); use a coarser resolution or raise the budget");
    g.rows = std::max(1, static_cast<int>(rows));
    g.ds_m = l.length() / g.rows;
    double max_w = 0;
    for (int r = 0; r <= g.rows; ++r) max_w = std::max(max_w, 2.0 * l.frame.half_width(r * g.ds_m));
    const double cols = std::ceil(max_w / res);
    if (cols > cfg_.max_columns)
      throw InputError(file_, 0,
                       "lanelet " + std::to_string(l.id) + " is " + std::to_string(max_w) +
                           " m wide: " + std::to_string(static_cast<long long>(cols)) +
                           " columns, beyond the budget of " + std::to_string(cfg_.max_columns));
    g.cols = std::max(1, static_cast<int>(cols));
    g.words = (g.cols + kBitsPerWord - 1) / kBitsPerWord;
    g.cell0 = cells;
    g.word0 = words;
    g.speed_mps = propagation_speed_mps(l, cfg_);
    g.both_ways = l.walkable;
    cells += g.cells();
    words += g.nwords();
    if (cells > cfg_.max_cells)
      throw InputError(file_, 0,
                       "the lane grids need more than " + std::to_string(cfg_.max_cells) + " cells at " +
                           std::to_string(res) +
                           " m (the max_cells budget); use a coarser resolution or raise the budget");
    grids_.push_back(g);
  }
  return {cells, words};
}

// Phase 3: the flat per-cell arrays and per-lane bitsets, within budget now.
void GridOcclusion::size_cell_arrays(const GridTotals& n) {
  cx_.resize(n.cells);
  cy_.resize(n.cells);
  area_.resize(n.cells);
  weight_.resize(n.cells);
  valid_.assign(n.words, 0);
  visible_.assign(n.words, 0);
  in_range_.assign(n.words, 0);
  occluded_.assign(n.words, 0);
  scratch_.assign(n.words, 0);
  effective_.assign(n.words, 0);
}

// Phase 4: cell geometry, in parallel per lane (each lane writes its own
// range): centre, area (shoelace over the corners) and validity (area > 0,
// centre on the lanelet).
void GridOcclusion::fill_cells() {
  for_lanes_building(grids_.size(), [&](std::size_t gi) {
    const LaneGrid& g = grids_[gi];
    const Lane& l = net_.lane(g.lane);
    for (int r = 0; r < g.rows; ++r) {
      // A row's cells share three rungs (its centre line and both edges).
      const LaneFrame::Rung mid = l.frame.rung((r + 0.5) * g.ds_m), lo = l.frame.rung(r * g.ds_m),
                            hi = l.frame.rung((r + 1) * g.ds_m);
      const double w = mid.half_width_m;
      for (int c = 0; c < g.cols; ++c) {
        const std::size_t i = g.cell0 + static_cast<std::size_t>(r) * g.cols + c;
        const double d = (2.0 * (c + 0.5) / g.cols - 1.0) * w;
        const Vec2 p = mid.at(d) - origin_;
        cx_[i] = static_cast<float>(p.x());
        cy_[i] = static_cast<float>(p.y());
        auto q = corners_between(g, lo, hi, c);
        double a = 0;
        for (int k = 0; k < 4; ++k) a += q[k].x() * q[(k + 1) % 4].y() - q[(k + 1) % 4].x() * q[k].y();
        a = 0.5 * a;
        area_[i] = static_cast<float>(std::max(0.0, a));
        if (a > 0 && l.contains(p + origin_))
          valid_[g.word0 + static_cast<std::size_t>(r) * g.words + c / 64] |= u64{1} << (c % 64);
      }
    }
  });
}

// Phase 5: overlaps. Where lanes overlap (intersections), a cell's area counts
// 1/m times when m lanes cover its centre, and it counts as occluded when any
// of the covering cells is occluded. Overlap candidates and links count
// against max_cells too: many lanelets stacked on one spot would otherwise
// need (lanes x cells) of them.
void GridOcclusion::build_overlap_aliases() {
  const std::vector<std::vector<Alias>> pairs = overlap_pairs(overlap_candidates());
  // Flattened per lane, in lane order (each lane's in its collection order).
  const std::size_t n = std::accumulate(pairs.begin(), pairs.end(), std::size_t{0},
                                        [](std::size_t k, const std::vector<Alias>& v) { return k + v.size(); });
  alias_from_.reserve(n);
  alias_to_.reserve(n);
  alias_begin_.push_back(0);
  for (auto& v : pairs) {
    for (auto [f, t] : v) {
      alias_from_.push_back(f);
      alias_to_.push_back(t);
    }
    alias_begin_.push_back(alias_from_.size());
  }
}

// Phase 5a: per lane, the other lanes whose bounding boxes meet its own.
std::vector<std::vector<int>> GridOcclusion::overlap_candidates() const {
  std::vector<std::vector<int>> cand(grids_.size());
  std::size_t ncand = 0;
  for (std::size_t a = 0; a < grids_.size(); ++a)
    for (std::size_t bb = 0; bb < grids_.size(); ++bb) {
      if (a == bb) continue;
      const Box2 &A = net_.lane(static_cast<int>(a)).box, &B = net_.lane(static_cast<int>(bb)).box;
      if (A.lo.x() <= B.hi.x() && B.lo.x() <= A.hi.x() && A.lo.y() <= B.hi.y() && B.lo.y() <= A.hi.y()) {
        cand[a].push_back(static_cast<int>(bb));
        if (++ncand > cfg_.max_cells) throw overlap_over_budget(file_, cfg_.max_cells, "candidate pairs");
      }
    }
  return cand;
}

// Phase 5b: in parallel per lane, each cell's weight (area / covering lanes)
// and its aliases: the cells of candidate lanes that hold its centre.
std::vector<std::vector<GridOcclusion::Alias>> GridOcclusion::overlap_pairs(const std::vector<std::vector<int>>& cand) {
  std::atomic<std::size_t> nalias{0};
  std::vector<std::vector<Alias>> pairs(grids_.size());
  for_lanes_building(grids_.size(), [&](std::size_t gi) {
    std::vector<Cover> cover(cand[gi].size());
    std::vector<std::size_t> hint(cand[gi].size(), 0);  // per candidate the segment of its last projection
    for (int gr = 0; gr < grids_[gi].rows; ++gr)
      if (!row_aliases(gi, gr, cand[gi], cover, hint, pairs[gi], nalias)) return;  // over budget: the error follows
  });
  if (nalias.load() > cfg_.max_cells) throw overlap_over_budget(file_, cfg_.max_cells, "overlap links");
  return pairs;
}

// How a candidate lane covers one row's cell centres: by none of them, by
// all that its box holds, or only a test per cell can tell.
enum class GridOcclusion::Cover : std::uint8_t { none, all, test };

// Phase 5b, one row: per candidate its Cover, the same answers as
// Lane::contains per cell: a row's centres lie on one rung (within
// rounding, `off_m`), and where no edge of the candidate's polygon comes
// near that segment they are all on one side of it, so one test answers for
// all. Then per cell its aliases and weight. False past the alias budget.
bool GridOcclusion::row_aliases(std::size_t gi, int gr, const std::vector<int>& cand, std::vector<Cover>& cover,
                                std::vector<std::size_t>& hint, std::vector<Alias>& pairs,
                                std::atomic<std::size_t>& nalias) {
  const LaneGrid& g = grids_[gi];
  const std::size_t i0 = g.cell0 + static_cast<std::size_t>(gr) * g.cols;
  auto centre = [&](int c) { return Vec2(Vec2(cx_[i0 + c], cy_[i0 + c]) + origin_); };
  const Vec2 a = centre(0), b = centre(g.cols - 1);
  Box2 row{a.cwiseMin(b), a.cwiseMax(b)};
  double off_m = 0;  // farthest centre from the segment ab
  for (int c = 1; c + 1 < g.cols; ++c) {
    const Vec2 p = centre(c);
    row = {row.lo.cwiseMin(p), row.hi.cwiseMax(p)};
    off_m = std::max(off_m, point_segment_distance(p, a, b));
  }
  for (std::size_t k = 0; k < cand.size(); ++k) {
    const Lane& ol = net_.lane(cand[k]);
    if (row.hi.x() < ol.box.lo.x() || ol.box.hi.x() < row.lo.x() || row.hi.y() < ol.box.lo.y() ||
        ol.box.hi.y() < row.lo.y())
      cover[k] = Cover::none;
    else if (ol.polygon_index.near_segment(a, b, 2 * off_m + kRowSideSlackM)) cover[k] = Cover::test;
    else cover[k] = ol.polygon_index.contains(a) ? Cover::all : Cover::none;
  }
  for (int gc = 0; gc < g.cols; ++gc) {
    if (nalias.load(std::memory_order_relaxed) > cfg_.max_cells) return false;
    const std::size_t i = i0 + gc;
    const Vec2 p = centre(gc);
    int m = 1;
    for (std::size_t k = 0; k < cand.size(); ++k) {
      const Lane& ol = net_.lane(cand[k]);
      if (cover[k] == Cover::none || !ol.box.contains(p)) continue;
      if (cover[k] == Cover::test && !ol.polygon_index.contains(p)) continue;
      auto fp = ol.frame.project(p, &hint[k]);
      if (!fp) continue;
      const LaneGrid& og = grids_[static_cast<std::size_t>(cand[k])];
      const int r = std::clamp(static_cast<int>(fp->s / og.ds_m), 0, og.rows - 1);
      const double w = ol.frame.half_width(fp->s);
      const int c = std::clamp(static_cast<int>((fp->d / w + 1.0) * 0.5 * og.cols), 0, og.cols - 1);
      // Past the budget, stop collecting (the error follows the loop).
      if (nalias.fetch_add(1, std::memory_order_relaxed) >= cfg_.max_cells) break;
      pairs.push_back({bit_index(g, gr, gc), bit_index(og, r, c)});
      ++m;
    }
    weight_[i] = area_[i] / static_cast<float>(m);
  }
  return true;
}

// Phase 6: invalid cells carry no weight. Row totals, for rows whose bits are
// all set; row circles (centre of the row's cell centres and the farthest of
// them), for the range test of a step.
void GridOcclusion::build_row_totals() {
  row_total_.assign(
      static_cast<std::size_t>(std::accumulate(grids_.begin(), grids_.end(), std::size_t{0},
                                               [](std::size_t n, const LaneGrid& g) { return n + g.rows; })),
      0.0);
  row0_.clear();
  row_circle_.assign(3 * row_total_.size(), 0.0f);
  std::size_t rt = 0;
  for (const LaneGrid& g : grids_) {
    row0_.push_back(rt);
    for (int r = 0; r < g.rows; ++r, ++rt) {
      const std::size_t c0 = g.cell0 + static_cast<std::size_t>(r) * g.cols;
      double mx = 0, my = 0;
      for (int c = 0; c < g.cols; ++c) {
        float& w = weight_[c0 + c];
        if (!valid(g, r, c)) w = 0.0f;
        row_total_[rt] += w;
        mx += cx_[c0 + c];
        my += cy_[c0 + c];
      }
      mx /= g.cols;
      my /= g.cols;
      double rad = 0;
      for (int c = 0; c < g.cols; ++c) rad = std::max(rad, std::hypot(cx_[c0 + c] - mx, cy_[c0 + c] - my));
      row_circle_[3 * rt] = static_cast<float>(mx);
      row_circle_[3 * rt + 1] = static_cast<float>(my);
      row_circle_[3 * rt + 2] = static_cast<float>(rad) + kRowReachSlackM;
    }
  }
}

// Phase 7: flow between lanes, successors (and predecessors of walkable
// lanes), then indexed by receiving lane (stable: per lane in build order).
void GridOcclusion::build_links() {
  for (const LaneGrid& g : grids_) {
    const Lane& l = net_.lane(g.lane);
    for (int s : l.successors) add_link(g, s, false);
    if (l.walkable)
      for (int p : l.predecessors) add_link(g, p, true);
  }
  std::stable_sort(links_.begin(), links_.end(), [](const Link& a, const Link& b) { return a.to < b.to; });
  links_in_begin_.assign(grids_.size() + 1, 0);
  for (const Link& k : links_) ++links_in_begin_[static_cast<std::size_t>(k.to) + 1];
  for (std::size_t i = 1; i < links_in_begin_.size(); ++i) links_in_begin_[i] += links_in_begin_[i - 1];
}

// Phase 7a: one link's column map, by fraction of the width at the joint:
// column j of `g` enters the columns of `to` that its width fraction spans.
void GridOcclusion::add_link(const LaneGrid& g, int to, bool backward) {
  const LaneGrid& t = grids_[static_cast<std::size_t>(to)];
  Link k{g.lane, to, backward, link_masks_.size()};
  link_masks_.resize(link_masks_.size() + static_cast<std::size_t>(g.cols) * t.words, 0);
  for (int j = 0; j < g.cols; ++j) {
    const int c0 = j * t.cols / g.cols;
    const int c1 = std::max(c0, ((j + 1) * t.cols + g.cols - 1) / g.cols - 1);
    for (int c = c0; c <= c1 && c < t.cols; ++c)
      link_masks_[k.mask0 + static_cast<std::size_t>(j) * t.words + c / 64] |= u64{1} << (c % 64);
  }
  links_.push_back(k);
}

// Phase 8: tracking buffers sized for the largest shift any update can make.
void GridOcclusion::size_tracking_buffers(std::size_t words) {
  double vmax = 0, dsmin = std::numeric_limits<double>::infinity();
  for (const LaneGrid& g : grids_) {
    vmax = std::max(vmax, g.speed_mps);
    dsmin = std::min(dsmin, g.ds_m);
  }
  // A shift of 2 * (longest lane) rows fills every row downstream of an
  // occluded one and every row of a successor's entry, exactly as any longer
  // shift would: cap there (a huge dt or speed limit must not size buffers).
  int max_rows = 0;
  for (const LaneGrid& g : grids_) max_rows = std::max(max_rows, g.rows);
  const double shift =
      grids_.empty() ? 0.0 : std::ceil(vmax * dt_s_ * cfg_.update_every * cfg_.cadence_steps / dsmin) + 1.0;
  max_shift_ = static_cast<int>(std::min(shift, 2.0 * max_rows + 1.0));
  overflow0_.resize(grids_.size());
  std::size_t ow = 0;
  for (std::size_t i = 0; i < grids_.size(); ++i) {
    overflow0_[i] = ow;
    ow += static_cast<std::size_t>(max_shift_) * grids_[i].words;
  }
  // 64 cells per word: the tracking buffers get the same budget as the cells.
  if (ow > cfg_.max_cells / 64 + words)
    throw InputError(file_, 0,
                     "tracking buffers for a shift of " + std::to_string(max_shift_) +
                         " rows per update exceed the max_cells budget; lower update_every or the speeds");
  overflow_fwd_.assign(ow, 0);
  overflow_bwd_.assign(ow, 0);
  remainder_.assign(grids_.size(), 0.0);
  shift_rows_.assign(grids_.size(), 0);
  lane_sums_.assign(grids_.size(), 0.0);
  lane_sums_all_.assign(grids_.size(), 0.0);
}

// Phase 9: per sensor, the polar depth buffer (squared depth per angular bin)
// and the owner of each bin's nearest edge; with several sensors, the bitsets
// that hold one sensor's cells before the union.
void GridOcclusion::size_depth_buffer() {
  depth0_.assign(1, 0);
  for (const SensorMount& m : sensors_)
    depth0_.push_back(depth0_.back() +
                      static_cast<std::size_t>(kernels::bins_for(static_cast<float>(m.range_m),
                                                                 static_cast<float>(0.5 * cfg_.resolution_m))));
  depth2_.assign(depth0_.back(), 0.0f);
  owner_.assign(depth2_.size(), -1);
  views_.assign(sensors_.size(), kernels::PolarView{});
  if (sensors_.size() > 1) {
    sensor_visible_.assign(visible_.size(), 0);
    sensor_in_range_.assign(visible_.size(), 0);
  }
}

GridOcclusion::~GridOcclusion() = default;

bool GridOcclusion::point_visible(const Vec2& world) const {
  const Vec2 p = world - origin_;
  for (std::size_t k = 0; k < views_.size(); ++k)
    if (views_[k].bins > 0 &&
        kernels::point_visible(depth_of(k), views_[k], static_cast<float>(p.x()), static_cast<float>(p.y())))
      return true;
  return false;
}

bool GridOcclusion::disc_in_view(const Vec2& world, double radius_m) const {
  const Vec2 p = world - origin_;
  for (std::size_t k = 0; k < views_.size(); ++k)
    if (views_[k].bins > 0 && kernels::circle_in_view(depth_of(k), views_[k], static_cast<float>(p.x()),
                                                      static_cast<float>(p.y()), static_cast<float>(radius_m)))
      return true;
  return false;
}

std::array<Vec2, 4> GridOcclusion::cell_corners(const LaneGrid& g, int r, int c) const {
  const LaneFrame& f = net_.lane(g.lane).frame;
  return corners_between(g, f.rung(r * g.ds_m), f.rung((r + 1) * g.ds_m), c);
}

// The corners of column c between the rungs of its row's edges (at s0 and s1).
std::array<Vec2, 4> GridOcclusion::corners_between(const LaneGrid& g, const LaneFrame::Rung& lo,
                                                   const LaneFrame::Rung& hi, int c) {
  const double f0 = 2.0 * c / g.cols - 1.0, f1 = 2.0 * (c + 1) / g.cols - 1.0;
  return {lo.at(f0 * lo.half_width_m), hi.at(f0 * hi.half_width_m), hi.at(f1 * hi.half_width_m),
          lo.at(f1 * lo.half_width_m)};
}

void GridOcclusion::reset() {
  initialised_ = false;
  std::fill(remainder_.begin(), remainder_.end(), 0.0);
}

double GridOcclusion::road_area_m2() const {
  double a = 0;
  for (float w : weight_) a += w;
  return a;
}

bool GridOcclusion::parallel() const { return cx_.size() >= kParallelCellThreshold; }

// Steps: (1) per sensor, the polar depth buffer of the occluders, (2) visible
// and in-range cells per lane (the union over the sensors), (3) tracking, (4)
// union areas, (5) visible targets. Allocation-free: every buffer was sized
// by the constructor.
void GridOcclusion::compute(int step, const EgoState&, const Outlines& occluders, const Outlines& targets,
                            StepResult& res) {
  for (std::size_t k = 0; k < sensors_.size(); ++k) build_depth_buffer(k, occluders);
  visible_cells();
  update_tracking(step);
  sum_areas(res);
  mark_visible_targets(targets);
}

// Step 1, sensor k: its polar view (from this step's pose) and, per angular
// bin, the squared depth of the nearest occluder edge (static segments, then
// this step's outlines, except those holding this sensor).
void GridOcclusion::build_depth_buffer(std::size_t k, const Outlines& occluders) {
  const SensorMount& m = sensors_[k];
  const Vec2 s = poses_[k].position - origin_;
  kernels::PolarView v;
  v.sx = static_cast<float>(s.x());
  v.sy = static_cast<float>(s.y());
  v.bins = static_cast<int>(depth0_[k + 1] - depth0_[k]);
  v.range_m = static_cast<float>(m.range_m);
  v.hx = static_cast<float>(std::cos(poses_[k].heading_rad));
  v.hy = static_cast<float>(std::sin(poses_[k].heading_rad));
  v.cos_half_fov = m.fov_deg >= 360.0 ? -2.0f : static_cast<float>(std::cos(0.5 * m.fov_deg * M_PI / 180.0));
  const std::span<float> depth = depth_of(k);
  const std::span<std::int32_t> owner(owner_.data() + depth0_[k], depth.size());
  kernels::depth_clear(depth, v);
  views_[k] = v;
  for (const Segment& g : static_segments_) kernels::depth_add_segment(depth, owner, v, g.ax, g.ay, g.bx, g.by, -1);
  // Outlines that bound no region (not usable()) are skipped. Scenario files
  // cannot produce them (the reader rejects such numbers); this guards
  // callers that fill Outlines themselves.
  for (const Segment& g : occluders.segments)
    if (usable(g) && occludes(g.owner, k)) kernels::depth_add_segment(depth, owner, v, g.ax, g.ay, g.bx, g.by, g.owner);
  for (const Circle& c : occluders.circles)
    if (usable(c) && occludes(c.owner, k)) kernels::depth_add_circle(depth, owner, v, c.cx, c.cy, c.radius_m, c.owner);
}

// Step 2: visible_ and in_range_ per lane, in parallel over lanes.
void GridOcclusion::visible_cells() {
  for_lanes(threads_->arena, grids_.size(), parallel(), [&](std::size_t i) { lane_visible_cells(i); });
}

// Step 2, one lane: sensor 0 writes visible_ and in_range_, every further
// sensor its own bits, ORed in (each lane writes only its own words, so lanes
// stay independent and the result is the same for any thread count).
void GridOcclusion::lane_visible_cells(std::size_t i) {
  const LaneGrid& g = grids_[i];
  u64* vis = visible_.data() + g.word0;
  u64* inr = in_range_.data() + g.word0;
  lane_sensor_cells(i, 0, vis, inr);
  for (std::size_t k = 1; k < sensors_.size(); ++k) {
    u64* svis = sensor_visible_.data() + g.word0;
    u64* sinr = sensor_in_range_.data() + g.word0;
    lane_sensor_cells(i, k, svis, sinr);
    for (std::size_t w = 0; w < g.nwords(); ++w) {
      vis[w] |= svis[w];
      inr[w] |= sinr[w];
    }
  }
}

// Step 2, one lane and sensor: a cell is visible when its centre is in range,
// in the field of view and not behind the depth of its bin
// (kernels::visibility_cells). Phase 1: a lane whose box is out of range is
// cleared; Phase 2: only rows that may reach into the sensor disc are tested,
// the others cleared; Phase 3: the test, then only valid cells count.
void GridOcclusion::lane_sensor_cells(std::size_t i, std::size_t k, u64* vis, u64* inr) {
  const LaneGrid& g = grids_[i];
  const kernels::PolarView& v = views_[k];
  const Vec2& e = poses_[k].position;
  const double range = sensors_[k].range_m;
  const Box2& b = net_.lane(g.lane).box;
  const double dx = std::max({b.lo.x() - e.x(), 0.0, e.x() - b.hi.x()});
  const double dy = std::max({b.lo.y() - e.y(), 0.0, e.y() - b.hi.y()});
  // Phase 1: the whole lane is out of range.
  if (dx * dx + dy * dy > range * range) {
    std::fill(vis, vis + g.nwords(), 0);
    std::fill(inr, inr + g.nwords(), 0);
    return;
  }
  // Phase 2: the rows that may be in range (long lanelets are mostly out).
  const auto [lo, hi] = rows_in_reach(i, v);
  if (hi < lo) {
    std::fill(vis, vis + g.nwords(), 0);
    std::fill(inr, inr + g.nwords(), 0);
    return;
  }
  const std::size_t w_lo = static_cast<std::size_t>(lo) * g.words, w_hi = static_cast<std::size_t>(hi + 1) * g.words;
  std::fill(vis, vis + w_lo, 0);
  std::fill(inr, inr + w_lo, 0);
  std::fill(vis + w_hi, vis + g.nwords(), 0);
  std::fill(inr + w_hi, inr + g.nwords(), 0);
  // Phase 3: the cell test on those rows, then only valid cells.
  const std::size_t c_lo = g.cell0 + static_cast<std::size_t>(lo) * g.cols;
  kernels::visibility_cells(v, depth_of(k), cx_.data() + c_lo, cy_.data() + c_lo, hi + 1 - lo, g.cols, g.words,
                            vis + w_lo, inr + w_lo);
  const u64* val = valid_.data() + g.word0;
  for (std::size_t w = 0; w < g.nwords(); ++w) {
    vis[w] &= val[w];
    inr[w] &= val[w];
  }
}

// The first and last row of lane i whose circle (centre of its cell centres,
// radius to the farthest) meets the sensor disc: centre within range + radius.
GridOcclusion::RowSpan GridOcclusion::rows_in_reach(std::size_t i, const kernels::PolarView& v) const {
  const LaneGrid& g = grids_[i];
  const float* rc = row_circle_.data() + 3 * row0_[i];
  const float sx = v.sx, sy = v.sy, rng = v.range_m;
  int lo = g.rows, hi = -1;
  for (int r = 0; r < g.rows; ++r) {
    const float ddx = rc[3 * r] - sx, ddy = rc[3 * r + 1] - sy, reach = rng + rc[3 * r + 2];
    if (ddx * ddx + ddy * ddy <= reach * reach) {
      lo = std::min(lo, r);
      hi = r;
    }
  }
  return {lo, hi};
}

// Step 4: visible area, the memoryless baseline (not visible now, counted
// like the tracked set) and the tracked occluded area. Lane sums are added
// in lane order: the same result for any thread count.
void GridOcclusion::sum_areas(StepResult& res) {
  for_lanes(threads_->arena, grids_.size(), parallel(), [&](std::size_t i) {
    const LaneGrid& g = grids_[i];
    lane_sums_[i] = kernels::weighted_sum(visible_.data() + g.word0, weight_.data() + g.cell0, g.rows, g.cols, g.words,
                                          row_total_.data() + row0_[i]);
  });
  for (double x : lane_sums_) res.visible_area_m2 += x;
  for (std::size_t w = 0; w < occluded_.size(); ++w) scratch_[w] = valid_[w] & ~visible_[w];
  res.memoryless_occluded_area_m2 = effective_sums(scratch_, false).in_range_m2;  // (not needed road-wide)
  const AreaPair occluded = effective_sums(occluded_);
  res.occluded_area_m2 = occluded.in_range_m2;
  res.occluded_area_all_m2 = occluded.all_m2;
}

// Step 4, one set: per lane, its bits OR the bits of the cells overlapping
// them (aliases), then weighted sums in range and road-wide.
GridOcclusion::AreaPair GridOcclusion::effective_sums(const std::vector<std::uint64_t>& bits, bool whole_road) {
  for_lanes(threads_->arena, grids_.size(), parallel(), [&](std::size_t i) {
    const LaneGrid& g = grids_[i];
    u64* e = effective_.data() + g.word0;
    const u64* o = bits.data() + g.word0;
    for (std::size_t w = 0; w < g.nwords(); ++w) e[w] = o[w];
    // Each alias writes only into this lane's words: lanes stay independent.
    for (std::size_t k = alias_begin_[i]; k < alias_begin_[i + 1]; ++k) {
      const std::uint64_t to = alias_to_[k], from = alias_from_[k];
      if ((bits[to / 64] >> (to % 64)) & 1u) effective_[from / 64] |= u64{1} << (from % 64);
    }
    const float* w = weight_.data() + g.cell0;
    const double* rt = row_total_.data() + row0_[i];
    lane_sums_[i] = kernels::weighted_sum_and(e, in_range_.data() + g.word0, w, g.rows, g.cols, g.words, rt);
    lane_sums_all_[i] = whole_road ? kernels::weighted_sum(e, w, g.rows, g.cols, g.words, rt) : 0.0;
  });
  AreaPair a;
  for (std::size_t i = 0; i < grids_.size(); ++i) {  // fixed order: same result for any thread count
    a.in_range_m2 += lane_sums_[i];
    a.all_m2 += lane_sums_all_[i];
  }
  return a;
}

// Step 5: a target is visible when some part of its outline is not behind
// the depth of some sensor (an outline is skipped once its owner is visible).
void GridOcclusion::mark_visible_targets(const Outlines& targets) {
  for (std::size_t k = 0; k < sensors_.size(); ++k) {
    const std::span<const float> depth = depth_of(k);
    const kernels::PolarView& v = views_[k];
    for (const Segment& g : targets.segments)
      if (!already_visible(g.owner) && usable(g) && kernels::segment_visible(depth, v, g.ax, g.ay, g.bx, g.by))
        mark_visible(g.owner);
    for (const Circle& c : targets.circles)
      if (!already_visible(c.owner) && usable(c) && kernels::circle_visible(depth, v, c.cx, c.cy, c.radius_m))
        mark_visible(c.owner);
  }
}

}  // namespace umbra
