// The disc tracking model of the grid (cfg.tracking_model "disc",
// docs/occlusion-tracking.md): per cell a time budget, grown by a max-plus
// chamfer transform within each lanelet (kernels/reach.hpp) and passed across
// joins by column pairs chosen by their metric distance, for as many rounds as
// one update's travel can cross lanelets.
#include <algorithm>
#include <cmath>
#include <limits>

#include "grid_threads.hpp"
#include "umbra/error.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/kernels/chamfer.hpp"
#include "umbra/kernels/reach.hpp"

namespace umbra {
namespace {
using kernels::RowKind;
// Join pairs are stencil steps: centres at most this many cells apart (a
// knight's move is sqrt(5) ~ 2.24 cells).
constexpr double kJoinPairCells = 2.5;
// The floor: budgets more than this many cells' travel short of a centre are
// dropped (at least the longest stencil step, see reach_floor).
constexpr double kFloorCells = 3.0;
// A cell is occluded when the reach comes within half a cell diagonal of its
// centre: then it may meet the cell, not only its centre (conservative).
constexpr double kMarkCells = 0.5 * 1.4142135623730951;
// Stencil of a sweep: (rows back, column offset) of each source.
constexpr auto& kStencil = kernels::kChamferStencil;
constexpr int kStencilSize = kernels::kChamferSteps;
// Per row and sweep direction: (cost0, cost1) per stencil step, then the
// lateral step's cost (see row_stencil_).
constexpr int kRowCoefficients = kernels::kChamferCoefficients;
}  // namespace

// Phase 10: per lane the cost per metre (chamfer factor / speed), floor and
// inflow ends; per link its column pairs; the rounds one update needs.
void GridOcclusion::build_reach() {
  disc_ = cfg_.tracking_model == "disc";
  reach_lanes_.assign(grids_.size(), {});
  if (disc_) row_stencil_.assign(2 * kRowCoefficients * row_total_.size(), 0.0f);
  std::size_t inbox = 0;
  double min_len = std::numeric_limits<double>::infinity(), vmax = 0;
  for (std::size_t i = 0; i < grids_.size(); ++i) {
    const LaneGrid& g = grids_[i];
    const Lane& l = net_.lane(g.lane);
    ReachLane& rl = reach_lanes_[i];
    rl.open_start = l.predecessors.empty();
    rl.open_end = l.walkable && l.successors.empty();
    rl.inbox0 = inbox;
    inbox += 2 * static_cast<std::size_t>(g.cols);
    if (!disc_) continue;
    min_len = std::min(min_len, l.length());
    vmax = std::max(vmax, g.speed_mps);
  }
  if (disc_) build_lane_costs();
  kind_.assign(row_total_.size(), static_cast<std::uint8_t>(RowKind::none));
  // Join pairs for both models (min_area_m2's pieces cross joins by them).
  pair_begin_.assign(1, 0);
  for (std::size_t k = 0; k < links_.size(); ++k) add_join_pairs(k);
  links_out_begin_.assign(grids_.size() + 1, 0);
  for (const Link& k : links_) ++links_out_begin_[static_cast<std::size_t>(k.from) + 1];
  for (std::size_t i = 1; i < links_out_begin_.size(); ++i) links_out_begin_[i] += links_out_begin_[i - 1];
  links_out_.assign(links_.size(), 0);
  std::vector<std::size_t> fill(links_out_begin_.begin(), links_out_begin_.end() - 1);
  for (std::size_t k = 0; k < links_.size(); ++k) links_out_[fill[static_cast<std::size_t>(links_[k].from)]++] = k;
  if (cfg_.min_area_m2 > 0) {
    piece_queue_.assign(cx_.size(), 0);
    piece_seen_.assign(cx_.size(), 0);
  }
  if (!disc_) return;
  pair_sweeps();
  reach_.assign(cx_.size(), kernels::kNoReach);
  inbox_.assign(inbox, kernels::kNoReach);
  vmax_mps_ = vmax;
  min_lanelet_m_ = min_len;
}

// Phase 10c, per lane: per row the chamfer factor and both sweep
// directions' step costs, the lane's cheapest cost per metre, floor and mark
// margin. (Not in parallel: one more parallel region in the construction
// gave TSan more of the stack-reuse reports that docs/reliability.md
// describes.)
void GridOcclusion::build_lane_costs() {
  std::vector<double> keys;  // chamfer_factor's per-cell gap keys, one row at a time
  for (std::size_t i = 0; i < grids_.size(); ++i) {
    const LaneGrid& g = grids_[i];
    ReachLane& rl = reach_lanes_[i];
    // Speed 0: nothing moves there (cost infinite); the lane keeps its budgets.
    const double inv_speed = g.speed_mps > 0 ? 1.0 / g.speed_mps : std::numeric_limits<double>::infinity();
    rl.cost_per_m = std::numeric_limits<float>::infinity();
    for (int r = 0; r < g.rows; ++r) {
      const float c = static_cast<float>(chamfer_factor(g, r, keys) * inv_speed);
      rl.cost_per_m = std::min(rl.cost_per_m, c);
      for (int dir : {+1, -1}) row_stencil(g, r, dir, c, stencil_at(i, r, dir));
    }
    rl.floor_s = g.speed_mps > 0 ? static_cast<float>(kFloorCells * cfg_.resolution_m * inv_speed) : 0.0f;
    rl.mark_s = g.speed_mps > 0 ? static_cast<float>(kMarkCells * cfg_.resolution_m * inv_speed) : 0.0f;
  }
}

// A path of length v * dt crosses at most ceil(v * dt / shortest lanelet) + 1
// joins; each round carries budgets over one join. Capped by the lane count
// plus one (a longer chain revisits a lanelet, which cannot raise it again).
int GridOcclusion::reach_rounds(double dt_s) const {
  if (grids_.empty()) return 0;
  const double hops = std::ceil(vmax_mps_ * dt_s / min_lanelet_m_) + 2.0;
  return static_cast<int>(std::min(hops, static_cast<double>(grids_.size()) + 1.0));
}

// Phase 10b: the whole sweeps' work items, lanes in order; each lane that
// kernels::reach_sweep_pair interleaves with another is paired with the next
// such lane.
void GridOcclusion::pair_sweeps() {
  sweep_items_.clear();
  std::size_t open = kNoLane;  // a lane that waits for its partner
  for (std::size_t i = 0; i < grids_.size(); ++i) {
    if (!kernels::reach_pair_interleaves(grids_[i].cols)) {
      sweep_items_.emplace_back(i, kNoLane);
    } else if (open == kNoLane) {
      open = sweep_items_.size();
      sweep_items_.emplace_back(i, kNoLane);
    } else {
      sweep_items_[open].second = i;
      open = kNoLane;
    }
  }
}

namespace {
// Most directions into a cell: the 7 stencil steps and the 2 lateral ones.
constexpr int kMaxDirections = kStencilSize + 2;
// Slack of the gap key (1 - cos of a gap, dimensionless) below a row's
// largest: cells within it get the exact atan2 test. The keys are within
// a few 1e-16 of the exact gaps' (|d key / d gap| <= 1), so this keeps the
// row's widest cell among them with a wide margin.
constexpr double kGapKeySlack = 1e-9;

double cross2(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

// The directions into cell (r, c) from its stencil sources and its lateral
// neighbours (those on the grid), and the straight step `ref`. In the order
// of their angles on a regular grid (from the neighbour at c + 1 round to
// the one at c - 1), so that gap_key's sort rarely moves one.
int cell_directions(const LaneGrid& g, const float* x, const float* y, int r, int c, Vec2& ref, Vec2* v) {
  const std::size_t b = static_cast<std::size_t>(r) * g.cols + c;
  auto dir_from = [&](int rr, int cc) {
    const std::size_t a = static_cast<std::size_t>(rr) * g.cols + cc;
    return Vec2(static_cast<double>(x[b]) - x[a], static_cast<double>(y[b]) - y[a]);
  };
  ref = dir_from(r - 1, c);
  int n = 0;
  auto add = [&](int rr, int cc) {
    if (rr >= 0 && cc >= 0 && cc < g.cols) v[n++] = dir_from(rr, cc);
  };
  add(r, c + 1);
  add(r - 1, c + 2);
  add(r - 1, c + 1);
  add(r - 2, c + 1);
  add(r - 1, c);
  add(r - 2, c - 1);
  add(r - 1, c - 1);
  add(r - 1, c - 2);
  add(r, c - 1);
  return n;
}

// The widest gap (rad) between the directions sorted by angle from `ref`, in
// [-pi, pi]: the stencil spans a half plane. One atan2 of (cross, dot) per
// direction, no wrap needed.
double exact_gap(const Vec2& ref, const Vec2* v, int n) {
  double ang[kMaxDirections];
  for (int k = 0; k < n; ++k) ang[k] = std::atan2(cross2(ref, v[k]), ref.dot(v[k]));
  for (int k = 1; k < n; ++k)  // insertion sort: at most 9 angles
    for (int m = k; m > 0 && ang[m] < ang[m - 1]; --m) std::swap(ang[m], ang[m - 1]);
  double worst = 0;
  for (int k = 1; k < n; ++k) worst = std::max(worst, ang[k] - ang[k - 1]);
  return worst;
}

// exact_gap without atan2, as a key monotone in the gap: the directions
// sorted by a pseudo-angle (same order, sign of zero included: copysign as
// atan2), then per neighbouring pair 1 - cos. False (no key) when a direction
// is zero or a pair is more than pi apart (or misordered by rounding): then
// only the exact test decides.
bool gap_key(const Vec2& ref, const Vec2* v, int n, double& key) {
  double p[kMaxDirections];
  int order[kMaxDirections];
  for (int k = 0; k < n; ++k) {
    const double cx = ref.dot(v[k]), cy = cross2(ref, v[k]), l1 = std::abs(cx) + std::abs(cy);
    if (!(l1 > 0) || !std::isfinite(l1)) return false;
    p[k] = std::copysign(1.0 - cx / l1, cy);
    order[k] = k;
  }
  for (int k = 1; k < n; ++k)  // insertion sort: at most 9 directions
    for (int m = k; m > 0 && p[order[m]] < p[order[m - 1]]; --m) std::swap(order[m], order[m - 1]);
  double norm[kMaxDirections];  // each direction's once (the same values as per pair)
  for (int k = 0; k < n; ++k) norm[k] = v[k].norm();
  key = 0;
  for (int k = 1; k < n; ++k) {
    const Vec2 &a = v[order[k - 1]], &b = v[order[k]];
    if (cross2(a, b) < 0) return false;
    key = std::max(key, 1.0 - a.dot(b) / (norm[order[k - 1]] * norm[order[k]]));
  }
  return true;
}
}  // namespace

// Row r's chamfer factor: cos(half the widest angle between neighbouring
// stencil directions into its cells), so that no stencil path costs more than
// the straight line (the bound of a chamfer decomposition into the two
// directions around it). Edge columns are left out when the lane is five or
// more cells wide: from there the bound meets the lane edge within a cell.
// 1 for a row without lateral moves. The widest gap is atan2's (exact_gap),
// but only for the cells whose gap key comes within kGapKeySlack of the
// row's largest (or that have no key): the row's maximum is among them, so
// the factor is bit for bit the one of the exact test on every cell.
float GridOcclusion::chamfer_factor(const LaneGrid& g, int r, std::vector<double>& keys) const {
  if (r < 1) return g.rows > 1 ? chamfer_factor(g, 1, keys) : 1.0f;
  const float *x = cx_.data() + g.cell0, *y = cy_.data() + g.cell0;
  const int margin = g.cols >= 5 ? 2 : 0;
  constexpr double kNoKey = std::numeric_limits<double>::infinity();
  keys.assign(static_cast<std::size_t>(g.cols), kNoKey);
  Vec2 ref, v[kMaxDirections];
  if (margin > 0 && r >= 2) {  // every direction on the grid: the vectorised keys
    kernels::gap_keys(x, y, g.cols, r, margin, g.cols - margin, keys.data());
  } else {
    for (int c = margin; c < g.cols - margin; ++c) {
      const int n = cell_directions(g, x, y, r, c, ref, v);
      double key = 0;
      if (gap_key(ref, v, n, key)) keys[static_cast<std::size_t>(c)] = key;
    }
  }
  double top = -std::numeric_limits<double>::infinity();  // largest key of the row
  for (int c = margin; c < g.cols - margin; ++c)
    if (keys[static_cast<std::size_t>(c)] != kNoKey) top = std::max(top, keys[static_cast<std::size_t>(c)]);
  double worst = 0;  // widest gap (rad)
  for (int c = margin; c < g.cols - margin; ++c) {
    const double key = keys[static_cast<std::size_t>(c)];
    if (key != std::numeric_limits<double>::infinity() && key < top - kGapKeySlack) continue;
    const int n = cell_directions(g, x, y, r, c, ref, v);
    worst = std::max(worst, exact_gap(ref, v, n));
  }
  return static_cast<float>(std::cos(0.5 * std::min(worst, M_PI * 0.999)));
}

float* GridOcclusion::stencil_at(std::size_t lane, int r, int dir) {
  return row_stencil_.data() + (2 * (row0_[lane] + static_cast<std::size_t>(r)) + (dir > 0 ? 0 : 1)) * kRowCoefficients;
}

// Row r's step costs for a sweep in direction dir (cost per metre `cost`):
// per stencil step an affine lower bound a + b * c of its length over the
// columns (the projection on the middle column's direction, lowered until it
// lies under every column's length: by Cauchy-Schwarz no more than the
// length), then the lateral step (the shortest between neighbours). The
// backward block (dir -1) is written after the forward one (build_reach).
void GridOcclusion::row_stencil(const LaneGrid& g, int r, int dir, float cost, float* out) const {
  const float *x = cx_.data() + g.cell0, *y = cy_.data() + g.cell0;
  auto at = [&](int rr, int cc) { return static_cast<std::size_t>(rr) * g.cols + cc; };
  for (int k = 0; k < kStencilSize; ++k) {
    const int sr = r - kStencil[k][0] * dir, off = kStencil[k][1];
    const int lo = std::max(0, -off), hi = std::min(g.cols, g.cols - off);
    out[2 * k] = out[2 * k + 1] = 0;
    if (sr < 0 || sr >= g.rows || hi <= lo) continue;
    auto vec = [&](int c) {
      return Vec2(static_cast<double>(x[at(r, c)]) - x[at(sr, c + off)],
                  static_cast<double>(y[at(r, c)]) - y[at(sr, c + off)]);
    };
    const Vec2 n = vec((lo + hi - 1) / 2).normalized();
    const double p0 = vec(lo).dot(n), p1 = vec(hi - 1).dot(n);
    double b = hi - 1 > lo ? (p1 - p0) / (hi - 1 - lo) : 0.0, a = p0 - b * lo;
    const double over = kernels::affine_excess(x + at(r, lo), y + at(r, lo), x + at(sr, lo + off), y + at(sr, lo + off),
                                               hi - lo, lo, n.x(), n.y(), a, b);
    a -= over;
    if (std::min(a + b * lo, a + b * (hi - 1)) < 0)
      a = std::max(0.0, std::min(p0, p1) - over), b = 0;  // degenerate rows
    out[2 * k] = static_cast<float>(a * cost);
    out[2 * k + 1] = static_cast<float>(b * cost);
  }
  if (dir < 0) {  // the lateral step does not depend on the direction: the forward block (just before) has it
    out[2 * kStencilSize] = out[2 * kStencilSize - kRowCoefficients];
    return;
  }
  double lat = std::numeric_limits<double>::infinity();
  for (int c = 1; c < g.cols; ++c)
    lat = std::min(lat, std::hypot(static_cast<double>(x[at(r, c)]) - x[at(r, c - 1)],
                                   static_cast<double>(y[at(r, c)]) - y[at(r, c - 1)]));
  out[2 * kStencilSize] = g.cols > 1 ? static_cast<float>(lat * cost) : 0.0f;
}

// Phase 10a: one link's column pairs, from its sender's exit row to its
// receiver's entry row, where the centres are at most kJoinPairCells cells
// apart; an exit column with none (a gap in the map) gets its nearest entry
// column at the cost of the pair distance. Cost per metre: the cheaper lane's.
void GridOcclusion::add_join_pairs(std::size_t li) {
  const Link& k = links_[li];
  const LaneGrid &f = grids_[static_cast<std::size_t>(k.from)], &t = grids_[static_cast<std::size_t>(k.to)];
  const int fr = k.backward ? 0 : f.rows - 1, tr = k.backward ? t.rows - 1 : 0;
  const std::size_t f0 = f.cell0 + static_cast<std::size_t>(fr) * f.cols,
                    t0 = t.cell0 + static_cast<std::size_t>(tr) * t.cols;
  const double cost = std::min(reach_lanes_[static_cast<std::size_t>(k.from)].cost_per_m,
                               reach_lanes_[static_cast<std::size_t>(k.to)].cost_per_m);
  const double reach_m = kJoinPairCells * cfg_.resolution_m;
  for (int a = 0; a < f.cols; ++a) {
    int nearest = 0;
    double best = std::numeric_limits<double>::infinity();
    bool any = false;
    for (int b = 0; b < t.cols; ++b) {
      const double d =
          std::hypot(static_cast<double>(cx_[f0 + a]) - cx_[t0 + b], static_cast<double>(cy_[f0 + a]) - cy_[t0 + b]);
      if (d < best) best = d, nearest = b;
      if (d > reach_m) continue;
      pair_from_.push_back(a);
      pair_to_.push_back(b);
      pair_cost_s_.push_back(static_cast<float>(d * cost));
      any = true;
    }
    if (!any) {
      pair_from_.push_back(a);
      pair_to_.push_back(nearest);
      pair_cost_s_.push_back(static_cast<float>(reach_m * cost));
    }
    if (pair_from_.size() > cfg_.max_cells)
      throw InputError(file_, 0,
                       "the joins between lanelets need more than " + std::to_string(cfg_.max_cells) +
                           " column pairs (the max_cells budget)");
  }
  pair_begin_.push_back(pair_from_.size());
}

// Budgets from "not visible now": 0 (reached) except where seen.
void GridOcclusion::reach_init() {
  std::fill(reach_.begin(), reach_.end(), 0.0f);
  std::fill(kind_.begin(), kind_.end(),
            static_cast<std::uint8_t>(RowKind::mixed));  // stale: reclassified by the finish
  for_lanes(threads_->arena, grids_.size(), parallel(), [&](std::size_t i) { reach_finish(i); });
  full_stale_ = true;
}

// One update of the disc model: (1) every lane adds dt and sweeps forward
// (walkable lanes backward too); (2) budgets cross joins, and lanes whose
// entry rows rose sweep again from there, until none rises or the rounds
// are spent. reach_finish (called by update_tracking) caps and subtracts.
void GridOcclusion::reach_update(double dt_s) {
  top_s_ = static_cast<float>(dt_s);
  const bool par = parallel();
  for_lanes(threads_->arena, sweep_items_.size(), par,
            [&](std::size_t k) { reach_sweep_whole(sweep_items_[k].first, sweep_items_[k].second); });
  full_stale_ = false;  // every full row now holds top_s_
  const int rounds = reach_rounds(dt_s);
  for (int round = 0; round < rounds; ++round) {
    if (!reach_exchange()) break;
    for_lanes(threads_->arena, grids_.size(), par, [&](std::size_t i) {
      ReachLane& rl = reach_lanes_[i];
      if (rl.pending & 1) reach_sweep(i, +1, 0.0f, true);
      if (rl.pending & 2) reach_sweep(i, -1, 0.0f, true);
      rl.pending = 0;
    });
  }
}

// One sweep over lane i's rows in direction dir (+1: increasing s): the
// kernel's sweep (kernels::reach_sweep: which rows it redoes, skips or
// fills, and where a sweep from the entry stops) over the lane's budgets,
// row kinds and step costs. A lane that only goes forward takes a raise at
// its end into that row alone.
void GridOcclusion::sweep_of(std::size_t i, int dir, float add_s, bool from_entry, kernels::ReachSweep& s) {
  const LaneGrid& g = grids_[i];
  const ReachLane& rl = reach_lanes_[i];
  s = kernels::ReachSweep{};
  s.lane = reach_.data() + g.cell0;
  s.kind = kind_.data() + row0_[i];
  s.cost = stencil_at(i, 0, dir);
  s.cost_stride = 2 * kRowCoefficients;
  s.rows = g.rows;
  s.cols = g.cols;
  s.dir = dir;
  s.visit = from_entry && dir < 0 && !g.both_ways ? 1 : g.rows;
  s.from_entry = from_entry;
  s.stale = full_stale_;  // full rows hold 0 (+ add_s = top), whatever their memory says
  s.add_s = add_s;
  s.floor_s = -rl.floor_s;
  s.top_s = top_s_;
}
// The lane's inbox is its sweeps' scratch (free during sweeps: taken in
// before they run).
void GridOcclusion::reach_sweep(std::size_t i, int dir, float add_s, bool from_entry) {
  kernels::ReachSweep s;
  sweep_of(i, dir, add_s, from_entry, s);
  kernels::reach_sweep(s, inbox_.data() + reach_lanes_[i].inbox0);
}
// The whole sweeps of lanes a and b (b kNoLane: a alone), forward then,
// where the lane goes both ways, backward; two lanes by
// kernels::reach_sweep_pair (the same bits as one by one).
void GridOcclusion::reach_sweep_whole(std::size_t a, std::size_t b) {
  if (b == kNoLane) {
    reach_sweep(a, +1, top_s_, false);
    if (grids_[a].both_ways) reach_sweep(a, -1, 0.0f, false);
    return;
  }
  float *scratch_a = inbox_.data() + reach_lanes_[a].inbox0, *scratch_b = inbox_.data() + reach_lanes_[b].inbox0;
  kernels::ReachSweep sa, sb;
  for (int dir : {+1, -1}) {
    const bool wa = dir > 0 || grids_[a].both_ways, wb = dir > 0 || grids_[b].both_ways;
    const float add_s = dir > 0 ? top_s_ : 0.0f;
    if (wa) sweep_of(a, dir, add_s, false, sa);
    if (wb) sweep_of(b, dir, add_s, false, sb);
    if (wa && wb) kernels::reach_sweep_pair(sa, sb, scratch_a, scratch_b);
    else if (wa) kernels::reach_sweep(sa, scratch_a);
    else if (wb) kernels::reach_sweep(sb, scratch_b);
  }
}

// Budgets across joins: (a) each lane gathers, over its incoming links, what
// the senders' exit rows pass into its inboxes (reads only); (b) each lane
// takes its inboxes into its entry rows and notes which rose. Returns
// whether any did. The same result for any thread count (max is exact).
bool GridOcclusion::reach_exchange() {
  const bool par = parallel();
  for_lanes(threads_->arena, grids_.size(), par, [&](std::size_t i) {
    const LaneGrid& t = grids_[i];
    float* in = inbox_.data() + reach_lanes_[i].inbox0;
    std::fill(in, in + 2 * static_cast<std::size_t>(t.cols), kernels::kNoReach);
    for (std::size_t li = links_in_begin_[i]; li < links_in_begin_[i + 1]; ++li) {
      const Link& k = links_[li];
      const LaneGrid& f = grids_[static_cast<std::size_t>(k.from)];
      const int fr = k.backward ? 0 : f.rows - 1;
      const float* src = reach_.data() + f.cell0 + static_cast<std::size_t>(fr) * f.cols;
      const std::size_t p0 = pair_begin_[li], n = pair_begin_[li + 1] - p0;
      kernels::reach_pairs(src, in + (k.backward ? t.cols : 0), pair_from_.data() + p0, pair_to_.data() + p0,
                           pair_cost_s_.data() + p0, n);
    }
  });
  bool any = false;
  for (std::size_t i = 0; i < grids_.size(); ++i) {
    const LaneGrid& t = grids_[i];
    ReachLane& rl = reach_lanes_[i];
    const float* in = inbox_.data() + rl.inbox0;
    float* first = reach_.data() + t.cell0;
    float* lastrow = reach_.data() + t.cell0 + static_cast<std::size_t>(t.rows - 1) * t.cols;
    for (int c = 0; c < t.cols; ++c) {
      if (in[c] > first[c] && in[c] >= -rl.floor_s) first[c] = in[c], rl.pending |= 1;
      if (in[t.cols + c] > lastrow[c] && in[t.cols + c] >= -rl.floor_s) lastrow[c] = in[t.cols + c], rl.pending |= 2;
    }
    any |= rl.pending != 0;
  }
  return any;
}

// End of a step for lane i: budgets capped at 0, cells seen now dropped, the
// occluded bits and row kinds from the budgets. Rows that hold nothing stay
// so; full rows with nothing seen become all 0 (without a write: see
// full_stale_) and all occluded where valid (in word operations); the others
// per cell (a stale full row's budgets are at least 0, so capped to 0 as
// its true ones). The lane's
// arrays are walked by local pointers: a store through them (64-bit words,
// bytes) could alias the members, which would be reloaded per row.
void GridOcclusion::reach_finish(std::size_t i) {
  const LaneGrid& g = grids_[i];
  const int rows = g.rows, cols = g.cols, words = g.words;
  const float mark_s = reach_lanes_[i].mark_s;
  std::uint8_t* kind = kind_.data() + row0_[i];
  float* v = reach_.data() + g.cell0;
  const std::uint64_t *valid = valid_.data() + g.word0, *visible = visible_.data() + g.word0;
  std::uint64_t* occluded = occluded_.data() + g.word0;
  constexpr auto kNone = static_cast<std::uint8_t>(RowKind::none), kFull = static_cast<std::uint8_t>(RowKind::full);
  for (int r = 0; r < rows; ++r, v += cols, valid += words, visible += words, occluded += words) {
    if (kind[r] == kNone) {
      for (int w = 0; w < words; ++w) occluded[w] = 0;
      continue;
    }
    bool seen = false;
    for (int w = 0; w < words; ++w) seen |= visible[w] != 0;
    if (kind[r] == kFull && !seen) {  // all 0 now; the budgets are left as they are (full_stale_)
      for (int w = 0; w < words; ++w) occluded[w] = valid[w];
      continue;
    }
    kind[r] = static_cast<std::uint8_t>(kernels::reach_finish_row(v, valid, visible, cols, mark_s, occluded));
  }
}

}  // namespace umbra
