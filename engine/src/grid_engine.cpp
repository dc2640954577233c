#include "umbra/grid_engine.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "umbra/error.hpp"
#include "umbra/kernels/bitgrid.hpp"
#include "umbra/kernels/visibility.hpp"
#include "tsan_sync.hpp"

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
// Most angular bins of the depth buffer (8 bytes each with the owner ids):
// range / resolution beyond this is a configuration error, not a scenario.
constexpr double kMaxBins = 1 << 24;
// Ego positions and occluder coordinates in the local frame beyond this are
// not meaningful (float precision) and would overflow the squared distances.
constexpr double kMaxLocalCoordinateM = 1e9;
bool usable(float v) { return std::abs(v) <= static_cast<float>(kMaxLocalCoordinateM); }  // false for NaN
}  // namespace

struct GridEngine::Threads {
  tbb::task_arena arena;
  explicit Threads(int n) : arena(n > 0 ? n : tbb::task_arena::automatic) {}
};

double propagation_speed_mps(const Lane& l, const EngineConfig& c) {
  if (c.speed_from_limit && l.speed_limit_mps) return *l.speed_limit_mps;
  if (l.walkable) return c.speed_sidewalk_mps;
  if (l.has_type(LaneletType::Highway) || l.has_type(LaneletType::Interstate)) return c.speed_highway_mps;
  if (l.has_type(LaneletType::Country)) return c.speed_country_mps;
  if (l.has_type(LaneletType::Urban) || l.has_type(LaneletType::Intersection)) return c.speed_urban_mps;
  return c.speed_other_mps;
}

GridEngine::GridEngine(const RoadNetwork& net, const EngineConfig& cfg, double dt_s, const std::string& file)
    : net_(net), cfg_(cfg), dt_s_(dt_s), file_(file) {
  check_config(cfg, file);
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) throw InputError(file, 0, "the time step must be a positive number of seconds");
  threads_ = std::make_unique<Threads>(cfg.threads);
  // The depth buffer's size follows from range and resolution (see design.md):
  // check it, in double, before it is converted or allocated.
  const double bins = std::max(64.0, std::ceil(8.0 * cfg.sensor_range_m / (0.5 * cfg.resolution_m)));
  if (bins > kMaxBins)
    throw InputError(file, 0, "sensor range " + std::to_string(cfg.sensor_range_m) + " m at resolution " +
                                  std::to_string(cfg.resolution_m) + " m needs " +
                                  std::to_string(static_cast<long long>(bins)) + " angular bins, beyond the limit of " +
                                  std::to_string(static_cast<long long>(kMaxBins)));
  const Box2 bounds = net.bounds();
  origin_ = 0.5 * (bounds.lo + bounds.hi);
  const double res = cfg.resolution_m;
  // Size every grid first, so the budget check happens before any big allocation.
  std::size_t cells = 0, words = 0;
  for (const Lane& l : net.lanes()) {
    LaneGrid g;
    g.lane = l.index;
    // In double first: a long lane at a fine resolution must reach the budget
    // check below, not overflow an int.
    const double rows = std::ceil(l.length() / res);
    if (!(rows <= std::min(static_cast<double>(cfg.max_cells), 1e9)))
      throw InputError(file, 0, "lanelet " + std::to_string(l.id) + " alone needs more than " +
                                    std::to_string(cfg.max_cells) + " cells at " + std::to_string(res) +
                                    " m (the max_cells budget); use a coarser resolution or raise the budget");
    g.rows = std::max(1, static_cast<int>(rows));
    g.ds_m = l.length() / g.rows;
    double max_w = 0;
    for (int r = 0; r <= g.rows; ++r) max_w = std::max(max_w, 2.0 * l.frame.width(r * g.ds_m));
    const double cols = std::ceil(max_w / res);
    if (cols > cfg.max_columns)
      throw InputError(file, 0, "lanelet " + std::to_string(l.id) + " is " + std::to_string(max_w) +
                                    " m wide: " + std::to_string(static_cast<long long>(cols)) +
                                    " columns, beyond the budget of " + std::to_string(cfg.max_columns));
    g.cols = std::max(1, static_cast<int>(cols));
    g.words = (g.cols + kBitsPerWord - 1) / kBitsPerWord;
    g.cell0 = cells;
    g.word0 = words;
    g.speed_mps = propagation_speed_mps(l, cfg);
    g.both_ways = l.walkable;
    cells += g.cells();
    words += g.nwords();
    if (cells > cfg.max_cells)
      throw InputError(file, 0, "the lane grids need more than " + std::to_string(cfg.max_cells) +
                                    " cells at " + std::to_string(res) +
                                    " m (the max_cells budget); use a coarser resolution or raise the budget");
    grids_.push_back(g);
  }
  cx_.resize(cells);
  cy_.resize(cells);
  area_.resize(cells);
  weight_.resize(cells);
  valid_.assign(words, 0);
  visible_.assign(words, 0);
  in_range_.assign(words, 0);
  occluded_.assign(words, 0);
  scratch_.assign(words, 0);
  effective_.assign(words, 0);
  // Cell geometry, in parallel per lane (each lane writes its own range).
  TsanLoop geometry_loop;
  geometry_loop.fork();
  tbb::parallel_for(std::size_t{0}, grids_.size(), [&](std::size_t gi) {
    TsanLoop::Task task(geometry_loop);
    const LaneGrid& g = grids_[gi];
    const Lane& l = net_.lane(g.lane);
    for (int r = 0; r < g.rows; ++r) {
      const double s = (r + 0.5) * g.ds_m;
      const double w = l.frame.width(s);
      for (int c = 0; c < g.cols; ++c) {
        const std::size_t i = g.cell0 + static_cast<std::size_t>(r) * g.cols + c;
        const double d = (2.0 * (c + 0.5) / g.cols - 1.0) * w;
        const Vec2 p = l.frame.point(s, d) - origin_;
        cx_[i] = static_cast<float>(p.x());
        cy_[i] = static_cast<float>(p.y());
        auto q = cell_corners(g, r, c);
        double a = 0;
        for (int k = 0; k < 4; ++k) a += q[k].x() * q[(k + 1) % 4].y() - q[(k + 1) % 4].x() * q[k].y();
        a = 0.5 * a;
        area_[i] = static_cast<float>(std::max(0.0, a));
        if (a > 0 && l.contains(p + origin_))
          valid_[g.word0 + static_cast<std::size_t>(r) * g.words + c / 64] |= u64{1} << (c % 64);
      }
    }
  });
  geometry_loop.join();
  // Overlaps: where lanes overlap (intersections), a cell's area counts 1/m
  // times when m lanes cover its centre, and it counts as occluded when any of
  // the covering cells is occluded.
  // Overlap candidates and links count against max_cells too: many lanelets
  // stacked on one spot would otherwise need (lanes x cells) of them.
  const auto over_budget = [&](const char* what) {
    return InputError(file, 0, std::string("the overlapping lanelets need more than ") + std::to_string(cfg.max_cells) +
                                   " " + what + " (the max_cells budget)");
  };
  std::vector<std::vector<int>> cand(grids_.size());
  std::size_t ncand = 0;
  for (std::size_t a = 0; a < grids_.size(); ++a)
    for (std::size_t bb = 0; bb < grids_.size(); ++bb) {
      if (a == bb) continue;
      const Box2 &A = net.lane(static_cast<int>(a)).box, &B = net.lane(static_cast<int>(bb)).box;
      if (A.lo.x() <= B.hi.x() && B.lo.x() <= A.hi.x() && A.lo.y() <= B.hi.y() && B.lo.y() <= A.hi.y()) {
        cand[a].push_back(static_cast<int>(bb));
        if (++ncand > cfg.max_cells) throw over_budget("candidate pairs");
      }
    }
  std::atomic<std::size_t> nalias{0};
  // Aliases as bit positions in the flat bitsets (word * 64 + bit), so a step
  // reads them without any lookup.
  auto bit_index = [&](const LaneGrid& g, int r, int c) {
    return static_cast<std::uint64_t>(g.word0 + static_cast<std::size_t>(r) * g.words + c / 64) * 64 +
           static_cast<std::uint64_t>(c % 64);
  };
  std::vector<std::vector<std::pair<std::uint64_t, std::uint64_t>>> pairs(grids_.size());
  TsanLoop alias_loop;
  alias_loop.fork();
  tbb::parallel_for(std::size_t{0}, grids_.size(), [&](std::size_t gi) {
    TsanLoop::Task task(alias_loop);
    const LaneGrid& g = grids_[gi];
    for (int gr = 0; gr < g.rows; ++gr)
      for (int gc = 0; gc < g.cols; ++gc) {
        if (nalias.load(std::memory_order_relaxed) > cfg_.max_cells) return;  // over budget: the error follows
        const std::size_t i = g.cell0 + static_cast<std::size_t>(gr) * g.cols + gc;
        const Vec2 p = Vec2(cx_[i], cy_[i]) + origin_;
        int m = 1;
        for (int o : cand[gi]) {
          const Lane& ol = net_.lane(o);
          if (!ol.contains(p)) continue;
          auto fp = ol.frame.project(p);
          if (!fp) continue;
          const LaneGrid& og = grids_[static_cast<std::size_t>(o)];
          const int r = std::clamp(static_cast<int>(fp->s / og.ds_m), 0, og.rows - 1);
          const double w = ol.frame.width(fp->s);
          const int c = std::clamp(static_cast<int>((fp->d / w + 1.0) * 0.5 * og.cols), 0, og.cols - 1);
          // Past the budget, stop collecting (the error follows the loop).
          if (nalias.fetch_add(1, std::memory_order_relaxed) >= cfg_.max_cells) break;
          pairs[gi].push_back({bit_index(g, gr, gc), bit_index(og, r, c)});
          ++m;
        }
        weight_[i] = area_[i] / static_cast<float>(m);
      }
  });
  alias_loop.join();
  if (nalias.load() > cfg.max_cells) throw over_budget("overlap links");
  alias_begin_.push_back(0);
  for (auto& v : pairs) {
    for (auto [f, t] : v) {
      alias_from_.push_back(f);
      alias_to_.push_back(t);
    }
    alias_begin_.push_back(alias_from_.size());
  }
  // Invalid cells carry no weight. Row totals, for rows whose bits are all set.
  row_total_.assign(static_cast<std::size_t>(std::accumulate(grids_.begin(), grids_.end(), std::size_t{0},
                                                             [](std::size_t n, const LaneGrid& g) { return n + g.rows; })),
                    0.0);
  row0_.clear();
  row_circle_.assign(3 * row_total_.size(), 0.0f);
  std::size_t rt = 0;
  for (const LaneGrid& g : grids_) {
    row0_.push_back(rt);
    for (int r = 0; r < g.rows; ++r, ++rt) {
      // The row's circle: centre of its cell centres and the farthest of them.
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
  // Flow between lanes: column maps by fraction of the width at the joint.
  for (const LaneGrid& g : grids_) {
    const Lane& l = net.lane(g.lane);
    auto add = [&](int to, bool backward) {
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
    };
    for (int s : l.successors) add(s, false);
    if (l.walkable)
      for (int p : l.predecessors) add(p, true);
  }
  std::stable_sort(links_.begin(), links_.end(), [](const Link& a, const Link& b) { return a.to < b.to; });
  links_in_begin_.assign(grids_.size() + 1, 0);
  for (const Link& k : links_) ++links_in_begin_[static_cast<std::size_t>(k.to) + 1];
  for (std::size_t i = 1; i < links_in_begin_.size(); ++i) links_in_begin_[i] += links_in_begin_[i - 1];
  // Tracking buffers sized for the largest shift any update can make.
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
  const double shift = grids_.empty() ? 0.0 : std::ceil(vmax * dt_s_ * cfg.update_every / dsmin) + 1.0;
  max_shift_ = static_cast<int>(std::min(shift, 2.0 * max_rows + 1.0));
  overflow0_.resize(grids_.size());
  std::size_t ow = 0;
  for (std::size_t i = 0; i < grids_.size(); ++i) {
    overflow0_[i] = ow;
    ow += static_cast<std::size_t>(max_shift_) * grids_[i].words;
  }
  // 64 cells per word: the tracking buffers get the same budget as the cells.
  if (ow > cfg.max_cells / 64 + words)
    throw InputError(file, 0, "tracking buffers for a shift of " + std::to_string(max_shift_) +
                                  " rows per update exceed the max_cells budget; lower update_every or the speeds");
  overflow_fwd_.assign(ow, 0);
  overflow_bwd_.assign(ow, 0);
  remainder_.assign(grids_.size(), 0.0);
  shift_rows_.assign(grids_.size(), 0);
  lane_sums_.assign(grids_.size(), 0.0);
  lane_sums_all_.assign(grids_.size(), 0.0);
  depth2_.assign(static_cast<std::size_t>(kernels::bins_for(static_cast<float>(cfg.sensor_range_m),
                                                            static_cast<float>(0.5 * res))),
                 0.0f);
  owner_.assign(depth2_.size(), -1);
}

GridEngine::~GridEngine() = default;

bool GridEngine::point_visible(const Vec2& world) const {
  if (view_.bins == 0) return false;
  const Vec2 p = world - origin_;
  return kernels::point_visible(depth2_, view_, static_cast<float>(p.x()), static_cast<float>(p.y()));
}

std::array<Vec2, 4> GridEngine::cell_corners(const LaneGrid& g, int r, int c) const {
  const Lane& l = net_.lane(g.lane);
  const double s0 = r * g.ds_m, s1 = (r + 1) * g.ds_m;
  const double f0 = 2.0 * c / g.cols - 1.0, f1 = 2.0 * (c + 1) / g.cols - 1.0;
  const double w0 = l.frame.width(s0), w1 = l.frame.width(s1);
  return {l.frame.point(s0, f0 * w0), l.frame.point(s1, f0 * w1), l.frame.point(s1, f1 * w1),
          l.frame.point(s0, f1 * w0)};
}

std::vector<float> local_segments(const std::vector<std::array<Vec2, 2>>& segments, const Vec2& origin) {
  std::vector<float> out;
  out.reserve(4 * segments.size());
  for (const auto& s : segments) {
    const Vec2 a = s[0] - origin, b = s[1] - origin;
    out.insert(out.end(), {static_cast<float>(a.x()), static_cast<float>(a.y()), static_cast<float>(b.x()),
                           static_cast<float>(b.y())});
  }
  return out;
}

void GridEngine::set_static_segments(const std::vector<std::array<Vec2, 2>>& segments) {
  static_seg_ = local_segments(segments, origin_);
}

void GridEngine::reset() {
  initialised_ = false;
  std::fill(remainder_.begin(), remainder_.end(), 0.0);
}

double GridEngine::road_area_m2() const {
  double a = 0;
  for (float w : weight_) a += w;
  return a;
}

template <class F>
static void for_lanes(tbb::task_arena& arena, std::size_t n, bool parallel, F&& f) {
  if (!parallel) {
    for (std::size_t i = 0; i < n; ++i) f(i);
    return;
  }
  TsanLoop loop;
  loop.fork();
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n), [&](const tbb::blocked_range<std::size_t>& r) {
      TsanLoop::Task task(loop);
      for (std::size_t i = r.begin(); i != r.end(); ++i) f(i);
    });
  });
  loop.join();
}

void GridEngine::propagate(double dt_s) {
  const bool par = cx_.size() >= kParallelCellThreshold;
  // Phase 1: dilate each lane along s; what passes an end goes to overflow.
  for_lanes(threads_->arena, grids_.size(), par, [&](std::size_t i) {
    const LaneGrid& g = grids_[i];
    // Fronts move by ceil of the travelled distance in rows, carrying the
    // (non-positive) remainder: never behind the continuous front, never more
    // than one row ahead, and no drift over any number of steps.
    const double travel = remainder_[i] + g.speed_mps * dt_s;
    // Clamped in double, before the conversion to int.
    const double kd = std::ceil(travel / g.ds_m - 1e-9);
    const int k = static_cast<int>(std::clamp(kd, 0.0, static_cast<double>(max_shift_)));
    // At the cap the lane saturates (see the constructor): no remainder to keep.
    remainder_[i] = kd > max_shift_ ? 0.0 : travel - k * g.ds_m;
    shift_rows_[i] = k;
    const u64* occ = occluded_.data() + g.word0;
    u64* out = scratch_.data() + g.word0;
    kernels::dilate_forward(occ, g.rows, g.words, k, out, overflow_fwd_.data() + overflow0_[i]);
    if (g.both_ways) {
      u64* tmp = effective_.data() + g.word0;
      kernels::dilate_backward(occ, g.rows, g.words, k, tmp, overflow_bwd_.data() + overflow0_[i]);
      for (std::size_t w = 0; w < g.nwords(); ++w) out[w] |= tmp[w];
    }
  });
  // Phase 2: each lane takes in what its neighbours pushed over their ends.
  for_lanes(threads_->arena, grids_.size(), par, [&](std::size_t i) {
    const LaneGrid& t = grids_[i];
    u64* out = scratch_.data() + t.word0;
    for (std::size_t li = links_in_begin_[i]; li < links_in_begin_[i + 1]; ++li) {
      const Link& k = links_[li];
      const LaneGrid& f = grids_[static_cast<std::size_t>(k.from)];
      const u64* ov = (k.backward ? overflow_bwd_ : overflow_fwd_).data() + overflow0_[static_cast<std::size_t>(k.from)];
      const int depth = std::min(shift_rows_[static_cast<std::size_t>(k.from)], t.rows);
      for (int o = 0; o < depth; ++o) {
        const u64* src = ov + static_cast<std::size_t>(o) * f.words;
        const int tr = k.backward ? t.rows - 1 - o : o;
        u64* dst = out + static_cast<std::size_t>(tr) * t.words;
        for (int w = 0; w < f.words; ++w) {
          u64 x = src[w];
          while (x) {
            const int j = w * 64 + std::countr_zero(x);
            x &= x - 1;
            const u64* m = link_masks_.data() + k.mask0 + static_cast<std::size_t>(j) * t.words;
            for (int tw = 0; tw < t.words; ++tw) dst[tw] |= m[tw];
          }
        }
      }
    }
  });
  // Phase 3: lateral spread, then what is seen now is not occluded.
  // At most max_columns: a wider spread fills every row anyway.
  const int k_lat = cfg_.lateral_speed_mps > 0
                        ? static_cast<int>(std::min(std::ceil(cfg_.lateral_speed_mps * dt_s / cfg_.resolution_m),
                                                    static_cast<double>(cfg_.max_columns)))
                        : 0;
  for_lanes(threads_->arena, grids_.size(), par, [&](std::size_t i) {
    const LaneGrid& g = grids_[i];
    u64* out = scratch_.data() + g.word0;
    kernels::spread_lateral(out, g.rows, g.words, g.cols, k_lat);
    u64* occ = occluded_.data() + g.word0;
    for (std::size_t w = 0; w < g.nwords(); ++w) occ[w] = out[w];
    kernels::and_not_and(occ, visible_.data() + g.word0, valid_.data() + g.word0, g.nwords());
  });
}

GridEngine::AreaPair GridEngine::effective_sums(const std::vector<std::uint64_t>& bits, bool whole_road) {
  const bool par = cx_.size() >= kParallelCellThreshold;
  for_lanes(threads_->arena, grids_.size(), par, [&](std::size_t i) {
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

StepResult GridEngine::step(int step, const EgoState& ego, const Occluders& occ, const Occluders& targets) {
  const auto t0 = std::chrono::steady_clock::now();
  // An ego state that is not finite (or absurdly far away) has no meaningful
  // view, and NaN would index the depth buffer out of bounds: reject it.
  const Vec2 s = ego.position - origin_;
  if (!(std::abs(s.x()) <= kMaxLocalCoordinateM && std::abs(s.y()) <= kMaxLocalCoordinateM) ||
      !std::isfinite(ego.orientation_rad) || !std::isfinite(ego.velocity_mps))
    throw InputError(file_, 0, "step " + std::to_string(step) + ": ego state (" + std::to_string(ego.position.x()) +
                                   ", " + std::to_string(ego.position.y()) + ", " +
                                   std::to_string(ego.orientation_rad) + " rad, " +
                                   std::to_string(ego.velocity_mps) +
                                   " m/s) is not finite or more than 1e9 m from the map");
  StepResult res;
  res.step = step;
  kernels::PolarView v;
  v.sx = static_cast<float>(s.x());
  v.sy = static_cast<float>(s.y());
  v.bins = static_cast<int>(depth2_.size());
  v.range_m = static_cast<float>(cfg_.sensor_range_m);
  v.hx = static_cast<float>(std::cos(ego.orientation_rad));
  v.hy = static_cast<float>(std::sin(ego.orientation_rad));
  v.cos_half_fov = cfg_.sensor_fov_deg >= 360.0 ? -2.0f
                                                 : static_cast<float>(std::cos(0.5 * cfg_.sensor_fov_deg * M_PI / 180.0));
  kernels::depth_clear(depth2_, v);
  view_ = v;
  for (std::size_t k = 0; k + 3 < static_seg_.size(); k += 4)
    kernels::depth_add_segment(depth2_, owner_, v, static_seg_[k], static_seg_[k + 1], static_seg_[k + 2],
                               static_seg_[k + 3], -1);
  // Occluders with a coordinate that is not finite (or beyond 1e9 m), and
  // circles whose radius is not positive, are ignored: they bound no region.
  // Scenario files cannot produce them (the reader rejects such numbers);
  // this guards callers that fill Occluders themselves.
  const auto seg_ok = [](const Occluders& o, std::size_t k) {
    return 4 * k + 3 < o.seg.size() && usable(o.seg[4 * k]) && usable(o.seg[4 * k + 1]) && usable(o.seg[4 * k + 2]) &&
           usable(o.seg[4 * k + 3]);
  };
  const auto circ_ok = [](const Occluders& o, std::size_t k) {
    return 3 * k + 2 < o.circ.size() && usable(o.circ[3 * k]) && usable(o.circ[3 * k + 1]) && o.circ[3 * k + 2] > 0 &&
           usable(o.circ[3 * k + 2]);
  };
  for (std::size_t k = 0; k < occ.seg_owner.size(); ++k)
    if (seg_ok(occ, k))
      kernels::depth_add_segment(depth2_, owner_, v, occ.seg[4 * k], occ.seg[4 * k + 1], occ.seg[4 * k + 2],
                                 occ.seg[4 * k + 3], occ.seg_owner[k]);
  for (std::size_t k = 0; k < occ.circ_owner.size(); ++k)
    if (circ_ok(occ, k))
      kernels::depth_add_circle(depth2_, owner_, v, occ.circ[3 * k], occ.circ[3 * k + 1], occ.circ[3 * k + 2],
                                occ.circ_owner[k]);
  const bool par = cx_.size() >= kParallelCellThreshold;
  const double range = cfg_.sensor_range_m;
  for_lanes(threads_->arena, grids_.size(), par, [&](std::size_t i) {
    const LaneGrid& g = grids_[i];
    const Box2& b = net_.lane(g.lane).box;
    const Vec2 e = ego.position;
    const double dx = std::max({b.lo.x() - e.x(), 0.0, e.x() - b.hi.x()});
    const double dy = std::max({b.lo.y() - e.y(), 0.0, e.y() - b.hi.y()});
    u64* vis = visible_.data() + g.word0;
    u64* inr = in_range_.data() + g.word0;
    if (dx * dx + dy * dy > range * range) {  // the whole lane is out of range
      std::fill(vis, vis + g.nwords(), 0);
      std::fill(inr, inr + g.nwords(), 0);
      return;
    }
    // Only rows that may reach into the sensor disc (their centre within range
    // + their radius): long lanelets are mostly out of range.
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
    const std::size_t c_lo = g.cell0 + static_cast<std::size_t>(lo) * g.cols;
    kernels::visibility_cells(v, depth2_, cx_.data() + c_lo, cy_.data() + c_lo, hi + 1 - lo, g.cols, g.words,
                              vis + w_lo, inr + w_lo);
    const u64* val = valid_.data() + g.word0;
    for (std::size_t w = 0; w < g.nwords(); ++w) {
      vis[w] &= val[w];
      inr[w] &= val[w];
    }
  });
  // Tracking.
  const bool update = cfg_.tracking && initialised_ && step % cfg_.update_every == 0;
  if (!cfg_.tracking || !initialised_) {
    for (std::size_t w = 0; w < occluded_.size(); ++w) occluded_[w] = valid_[w] & ~visible_[w];
    initialised_ = true;
  } else if (update) {
    propagate(dt_s_ * cfg_.update_every);
  } else {
    kernels::and_not_and(occluded_.data(), visible_.data(), valid_.data(), occluded_.size());
  }
  // Areas.
  for_lanes(threads_->arena, grids_.size(), par, [&](std::size_t i) {
    const LaneGrid& g = grids_[i];
    lane_sums_[i] = kernels::weighted_sum(visible_.data() + g.word0, weight_.data() + g.cell0, g.rows, g.cols, g.words,
                                          row_total_.data() + row0_[i]);
  });
  for (double x : lane_sums_) res.visible_area_m2 += x;
  // The memoryless baseline (not visible now), counted like the tracked set.
  for (std::size_t w = 0; w < occluded_.size(); ++w) scratch_[w] = valid_[w] & ~visible_[w];
  res.memoryless_occluded_area_m2 = effective_sums(scratch_, false).in_range_m2;  // (not needed road-wide)
  const AreaPair occluded = effective_sums(occluded_);
  res.occluded_area_m2 = occluded.in_range_m2;
  res.occluded_area_all_m2 = occluded.all_m2;
  // Visible obstacles: some part of the outline is not behind the depth.
  std::fill(visible_obstacle_.begin(), visible_obstacle_.end(), 0);
  auto mark = [&](std::int32_t id) {
    if (id >= 0 && static_cast<std::size_t>(id) < visible_obstacle_.size()) visible_obstacle_[static_cast<std::size_t>(id)] = 1;
  };
  for (std::size_t k = 0; k < targets.seg_owner.size(); ++k) {
    const std::int32_t id = targets.seg_owner[k];
    if (id >= 0 && static_cast<std::size_t>(id) < visible_obstacle_.size() && visible_obstacle_[static_cast<std::size_t>(id)]) continue;
    if (seg_ok(targets, k) && kernels::segment_visible(depth2_, v, targets.seg[4 * k], targets.seg[4 * k + 1], targets.seg[4 * k + 2],
                                 targets.seg[4 * k + 3]))
      mark(id);
  }
  for (std::size_t k = 0; k < targets.circ_owner.size(); ++k)
    if (circ_ok(targets, k) && kernels::circle_visible(depth2_, v, targets.circ[3 * k], targets.circ[3 * k + 1], targets.circ[3 * k + 2]))
      mark(targets.circ_owner[k]);
  for (char c : visible_obstacle_) res.visible_obstacles += c;
  res.step_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace umbra
