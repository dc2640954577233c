// The safety module's vehicle phantom search (update(), step 4): occluded
// regions of the candidate lanes, a spawn point per region and class, its
// fit tested on summed-area tables of the region's occluded cells.
#include <algorithm>
#include <bit>
#include <cmath>

#include "safety_impl.hpp"

namespace umbra {
namespace {
using safety_detail::touches_visible;
using safety_detail::u64;
using safety_detail::VehicleKind;
// Occluded regions examined per lanelet, from its downstream end: bounds the
// candidate buffer (SafetyModule::Impl::size_scratch).
constexpr int kMaxRegionsPerLane = 4;
// A phantom centre this close to a crossing is on it (m).
constexpr double kOnCrossingM = 1e-6;
}  // namespace

// update(), steps 4 and 5: the row masks of lane g, its occluded cells in the
// window (win_s0, win_s1), and with_tables their summed-area tables; returns
// their total area. O(occluded cells), O(cells) with the tables.
double SafetyModule::Impl::build_masks(const LaneGrid& g, bool with_tables) {
  double total = 0;
  for (int r = 0; r < g.rows; ++r) {
    double ra = 0;
    for (int w = 0; w < g.words; ++w) {
      const std::size_t wi = g.word0 + static_cast<std::size_t>(r) * g.words + w;
      u64 x = occ[wi], keep = 0;
      while (x) {
        const int b = std::countr_zero(x);
        x &= x - 1;
        const std::size_t c = g.cell0 + static_cast<std::size_t>(r) * g.cols + static_cast<std::size_t>(w * 64 + b);
        if (in_window(c)) {
          keep |= u64{1} << b;
          ra += area[c];
        }
      }
      rowmask[static_cast<std::size_t>(r) * g.words + w] = keep;
    }
    row_area[static_cast<std::size_t>(r)] = ra;
    total += ra;
  }
  if (with_tables) build_tables(g);
  return total;
}

// update(), step 4: sat_area / sat_count at (r + 1, c + 1) hold the area and
// count of the masked cells in rows [0, r] x columns [0, c].
void SafetyModule::Impl::build_tables(const LaneGrid& g) {
  const std::size_t W = static_cast<std::size_t>(g.cols) + 1;
  std::fill_n(sat_area.begin(), W, 0.0);
  std::fill_n(sat_count.begin(), W, 0);
  for (int r = 0; r < g.rows; ++r) {
    const std::size_t up = static_cast<std::size_t>(r) * W, row = up + W;
    sat_area[row] = 0;
    sat_count[row] = 0;
    double a = 0;
    int n = 0;
    for (int c = 0; c < g.cols; ++c) {
      if (rowmask[static_cast<std::size_t>(r) * g.words + c / 64] >> (c % 64) & 1u) {
        a += area[g.cell0 + static_cast<std::size_t>(r) * g.cols + static_cast<std::size_t>(c)];
        ++n;
      }
      sat_area[row + c + 1] = sat_area[up + c + 1] + a;
      sat_count[row + c + 1] = sat_count[up + c + 1] + n;
    }
  }
}

// update(), step 4: the sum of table t over rows [r0, r1] x columns [c0, c1]
// (clipped to the grid; 0 when empty).
double SafetyModule::Impl::table_sum(const LaneGrid& g, const std::vector<double>& t, int r0, int r1, int c0,
                                     int c1) const {
  r0 = std::max(r0, 0);
  c0 = std::max(c0, 0);
  r1 = std::min(r1, g.rows - 1);
  c1 = std::min(c1, g.cols - 1);
  if (r1 < r0 || c1 < c0) return 0;
  const std::size_t W = static_cast<std::size_t>(g.cols) + 1;
  auto at = [&](int r, int c) { return t[static_cast<std::size_t>(r) * W + static_cast<std::size_t>(c)]; };
  return at(r1 + 1, c1 + 1) - at(r0, c1 + 1) - at(r1 + 1, c0) + at(r0, c0);
}

int SafetyModule::Impl::table_count(const LaneGrid& g, int r0, int r1, int c0, int c1) const {
  if (r0 < 0 || c0 < 0 || r1 >= g.rows || c1 >= g.cols || r1 < r0 || c1 < c0) return 0;
  const std::size_t W = static_cast<std::size_t>(g.cols) + 1;
  auto at = [&](int r, int c) { return sat_count[static_cast<std::size_t>(r) * W + static_cast<std::size_t>(c)]; };
  return at(r1 + 1, c1 + 1) - at(r0, c1 + 1) - at(r1 + 1, c0) + at(r0, c0);
}

// update(), steps 4 and 5: whether row r of the masks has a cell.
bool SafetyModule::Impl::row_any(const LaneGrid& g, int r) const {
  for (int w = 0; w < g.words; ++w)
    if (rowmask[static_cast<std::size_t>(r) * g.words + w]) return true;
  return false;
}

// update(), step 5: acc = AND of the row masks of rows [lo, hi]: cells
// occluded along a footprint's whole length.
void SafetyModule::Impl::and_rows(const LaneGrid& g, int lo, int hi) {
  for (int w = 0; w < g.words; ++w) {
    u64 a = ~u64{0};
    for (int q = lo; q <= hi; ++q) a &= rowmask[static_cast<std::size_t>(q) * g.words + w];
    acc[static_cast<std::size_t>(w)] = a;
  }
}

// update(), step 4: vehicle candidates in the occluded regions of each
// candidate lane (crossing lanes, and with phantoms_on_route the route's),
// regions from the lane's downstream end.
void SafetyModule::find_vehicle_candidates(std::span<const Observation> observations) {
  if (!(cfg_.max_vehicles > 0)) return;
  const RoadNetwork& net = eng_.network();
  Impl& m = *impl_;
  m.win_s0 = static_cast<float>(m.s_ego + cfg_.vehicle_search_begin_m);
  m.win_s1 = static_cast<float>(m.s_ego + cfg_.vehicle_search_end_m);
  const std::span<const LaneGrid> grids = eng_.grids();
  for (int li : m.candidate_lanes) {
    const LaneGrid& g = grids[static_cast<std::size_t>(li)];
    // Paths from here whose crossing lies ahead of the ego, within the search.
    if (m.first_aoi_crossing(li, m.s_ego, m.win_s1) < 0) continue;
    if (m.build_masks(g, true) < cfg_.min_occluded_area_m2) continue;
    int r = g.rows - 1, regions = 0;
    while (r >= 0 && regions < kMaxRegionsPerLane) {
      while (r >= 0 && !m.row_any(g, r)) --r;
      if (r < 0) break;
      const int hi = r;
      double reg_area = 0;
      while (r >= 0 && m.row_any(g, r)) reg_area += m.row_area[static_cast<std::size_t>(r--)];
      const int lo = r + 1;
      ++regions;
      if (reg_area < cfg_.min_occluded_area_m2) continue;
      // A region running into a successor that is itself a candidate with
      // occluded cells at its start belongs to that successor's front.
      if (hi == g.rows - 1 && m.region_continues(net, grids, li)) continue;
      add_region_candidates(li, lo, hi, reg_area, observations);
    }
  }
}

// update(), step 4 for one lane: cross_s of its first path whose crossing
// lies in [s0, s1] along the reference path; a route lane's own path always
// counts (-1: none).
double SafetyModule::Impl::first_aoi_crossing(int lane, double s0, double s1) const {
  for (std::size_t p = paths_begin[static_cast<std::size_t>(lane)]; p < paths_begin[static_cast<std::size_t>(lane) + 1];
       ++p)
    if (paths[p].on_route || (paths[p].cross_gamma_s >= s0 && paths[p].cross_gamma_s <= s1)) return paths[p].cross_s;
  return -1;
}

// update(), step 4 for a region at the end of a lane: whether a successor that
// is a candidate lane has occluded cells in the window.
bool SafetyModule::Impl::region_continues(const RoadNetwork& net, std::span<const LaneGrid> grids, int lane) const {
  bool continues = false;
  for (int sx : net.lane(lane).successors) {
    if (!std::binary_search(candidate_lanes.begin(), candidate_lanes.end(), sx)) continue;
    const LaneGrid& sg = grids[static_cast<std::size_t>(sx)];
    for (int w = 0; w < sg.words && !continues; ++w) {
      u64 x = occ[sg.word0 + static_cast<std::size_t>(w)];
      while (x && !continues) {
        const int b = std::countr_zero(x);
        x &= x - 1;
        continues = in_window(sg.cell0 + static_cast<std::size_t>(w * 64 + b));
      }
    }
  }
  return continues;
}

// update(), step 4 for one region (rows [lo, hi] of lane li): per enabled
// class, the first spawn point in search order (vehicle_order) where it fits
// (vehicle_fit) clear of visible obstacles, with a crossing ahead.
void SafetyModule::add_region_candidates(int li, int lo, int hi, double reg_area,
                                         std::span<const Observation> observations) {
  Impl& m = *impl_;
  const LaneGrid& g = eng_.grids()[static_cast<std::size_t>(li)];
  const Lane& lane = eng_.network().lane(g.lane);
  const bool nearest = m.nearest_first;
  m.order_rows(g, lo, hi, nearest);
  for (const VehicleKind& k : safety_detail::vehicle_kinds(cfg_)) {
    if (!k.on || reg_area < k.cls->min_area_m2) continue;
    Impl::Candidate c{};
    c.type = k.type;
    // The first spawn point that fits and still has a crossing ahead of its
    // front; the gap to that crossing gives the time to the path.
    double gap = -1;
    for (const Impl::RowKey& rk : m.order) {
      if (!m.place_at(lane, g, rk, k, cfg_, observations, c)) continue;
      gap = m.crossing_gap(li, c.s, k.cls->length_m, m.s_ego, m.win_s1);
      if (gap >= 0) break;
    }
    if (gap < 0) continue;
    c.time_to_path_s = gap / k.cls->speed_mps;
    if (!nearest) c.rank_key = c.time_to_path_s;
    m.candidates.push_back(c);
  }
}

// update(), step 4: the rows [lo, hi] of a region as spawn rows with their
// skeleton column (the middle of the row's occluded run nearest the lane
// centre), from the downstream front, or nearest the ego first by
// (s - s_ego)^2 + d^2 along the reference path. Rows whose skeleton cell is
// less than vehicle_point_min_ahead_m ahead are left out (nearest only).
void SafetyModule::Impl::order_rows(const LaneGrid& g, int lo, int hi, bool nearest) {
  order.clear();
  for (int r = hi; r >= lo; --r) {
    const int c = skeleton_column(g, r);
    if (c < 0) continue;
    const std::size_t cell = g.cell0 + static_cast<std::size_t>(r) * g.cols + static_cast<std::size_t>(c);
    const double ds = static_cast<double>(cell_gs[cell]) - s_ego, dd = cell_gd[cell];
    order.push_back({nearest ? ds * ds + dd * dd : static_cast<double>(hi - r), r, c});
  }
  if (nearest)
    std::sort(order.begin(), order.end(),
              [](const RowKey& a, const RowKey& b) { return a.key != b.key ? a.key < b.key : a.row > b.row; });
}

// update(), step 4: the skeleton column of row r: the middle of its occluded
// run nearest the lane centre (-1: the row is empty).
int SafetyModule::Impl::skeleton_column(const LaneGrid& g, int r) const {
  int best = -1, run = 0;
  double best_off = 1e300;
  for (int c = 0; c <= g.cols; ++c) {
    const bool set = c < g.cols && (rowmask[static_cast<std::size_t>(r) * g.words + c / 64] >> (c % 64) & 1u);
    if (set) {
      ++run;
      continue;
    }
    if (run > 0) {
      const int mid = c - run + run / 2;
      const double off = std::fabs(mid + 0.5 - 0.5 * g.cols);
      if (off < best_off) {
        best_off = off;
        best = mid;
      }
    }
    run = 0;
  }
  return best;
}

// update(), step 4: class k's fit rectangle centred on spawn row rk. partial:
// centred on the skeleton column, its overlap with the window's occluded
// cells at least the class's min_area_m2; whole: every cell under it
// occluded, in the columns nearest the centre (or the rightmost, bicycles).
// The rectangle is rounded up to whole rows and columns: the overlap may
// exceed the exact one by up to a row's and a column's worth of cells, so a
// phantom may appear where the exact overlap falls just short (over-covers).
// The spawn cell must lie vehicle_point_min_ahead_m ahead of the ego.
bool SafetyModule::Impl::place_at(const Lane& lane, const LaneGrid& g, const RowKey& rk, const VehicleKind& k,
                                  const SafetyConfig& cfg, std::span<const Observation> observations,
                                  Candidate& out) const {
  const std::size_t spawn = g.cell0 + static_cast<std::size_t>(rk.row) * g.cols + static_cast<std::size_t>(rk.col);
  if (!(static_cast<double>(cell_gs[spawn]) - s_ego >= cfg.vehicle_point_min_ahead_m)) return false;
  const double fl = k.cls->fit_length_m, fw = k.cls->fit_width_m;
  const int nl = std::max(1, static_cast<int>(std::ceil(fl / g.ds_m - 1e-9)));
  const int r0 = rk.row - nl / 2, r1 = r0 + nl - 1;
  const double sc = (r0 + 0.5 * nl) * g.ds_m;
  const double half_w = lane.frame.half_width(std::clamp(sc, 0.0, lane.length()));
  const int nw = std::max(1, static_cast<int>(std::ceil(fw / (2.0 * half_w / g.cols) - 1e-9)));
  int c0 = -1;
  if (whole_fit) {
    if (nw > g.cols) return false;
    c0 = whole_fit_column(g, r0, r1, nw, k.right);
  } else {
    const int w = std::min(nw, g.cols);
    c0 = std::clamp(rk.col - w / 2, 0, g.cols - w);
    if (table_sum(g, sat_area, r0, r1, c0, c0 + nw - 1) < k.cls->min_area_m2) c0 = -1;
  }
  if (c0 < 0) return false;
  const double dc = std::clamp((2.0 * (c0 + 0.5 * std::min(nw, g.cols)) / g.cols - 1.0) * half_w, -half_w, half_w);
  const Vec2 p = lane.frame.point(sc, dc);
  const double h = lane.frame.heading(std::clamp(sc, 0.0, lane.length()));
  if (touches_visible(observations, p, h, fl, fw)) return false;
  out.lane = g.lane;
  out.row = rk.row;
  out.col = c0;
  out.position = p;
  out.orientation_rad = h;
  out.s = sc;
  out.d = dc;
  const double ds = static_cast<double>(cell_gs[spawn]) - s_ego, dd = cell_gd[spawn];
  out.rank_key = ds * ds + dd * dd;
  return true;
}

// update(), step 4, whole fit: the first column of nw columns whose cells in
// rows [r0, r1] are all occluded, the rightmost (column 0 side) when `right`,
// else nearest the centre (-1: none, or the rows leave the grid).
int SafetyModule::Impl::whole_fit_column(const LaneGrid& g, int r0, int r1, int nw, bool right) const {
  if (r0 < 0 || r1 >= g.rows) return -1;
  const int full = (r1 - r0 + 1) * nw;
  int best = -1;
  double best_off = 1e300;
  for (int c = 0; c + nw <= g.cols; ++c) {
    if (table_count(g, r0, r1, c, c + nw - 1) != full) continue;
    if (right) return c;
    const double off = std::fabs(c + 0.5 * nw - 0.5 * g.cols);
    if (off < best_off) {
      best_off = off;
      best = c;
    }
  }
  return best;
}

// update(), step 4 for one candidate: the distance from its front (centre at
// s, length_m long) to the nearest crossing ahead with its reference-path
// position in [s0, s1]; 0 on a route lane's own path (-1: none).
double SafetyModule::Impl::crossing_gap(int lane, double s, double length_m, double s0, double s1) const {
  double best = -1;
  for (std::size_t p = paths_begin[static_cast<std::size_t>(lane)]; p < paths_begin[static_cast<std::size_t>(lane) + 1];
       ++p) {
    const auto& path = paths[p];
    if (path.on_route) return 0.0;
    if (path.cross_gamma_s < s0 || path.cross_gamma_s > s1) continue;
    // Counts while the phantom's centre has not passed the crossing (a phantom
    // in the crossing is the most critical one). The tolerance keeps a centre
    // exactly on it from depending on the last bit of the arithmetic.
    const double gap = path.cross_s - (s + 0.5 * length_m);
    if (gap >= -0.5 * length_m - kOnCrossingM && (best < 0 || gap < best)) best = std::max(0.0, gap);
  }
  return best;
}

}  // namespace umbra
