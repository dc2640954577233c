// Kernel throughput in cells per second (items/s), one core.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "umbra/kernels/bitgrid.hpp"
#include "umbra/kernels/reach.hpp"
#include "umbra/kernels/visibility.hpp"

namespace {
using umbra::kernels::PolarView;

// Visibility test of cells against a depth buffer holding 50 box occluders.
void BM_VisibilityCells(benchmark::State& st) {
  const int rows = 4000, cols = 16;  // a 1 km lane at 0.25 m, 4 m wide
  std::vector<float> cx(static_cast<std::size_t>(rows) * cols), cy(cx.size());
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      cx[static_cast<std::size_t>(r) * cols + c] = -50.0f + 0.025f * r;
      cy[static_cast<std::size_t>(r) * cols + c] = -2.0f + 0.25f * c + 0.01f * r;
    }
  PolarView v;
  v.bins = umbra::kernels::bins_for(60.0f, 0.125f);
  std::vector<float> depth(static_cast<std::size_t>(v.bins));
  umbra::kernels::depth_clear(depth, v);
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-40, 40);
  for (int i = 0; i < 50; ++i) {
    const float x = u(rng), y = u(rng);
    umbra::kernels::depth_add_segment(depth, {}, v, x, y, x + 2, y, i);
    umbra::kernels::depth_add_segment(depth, {}, v, x + 2, y, x + 2, y + 4, i);
  }
  std::vector<std::uint64_t> vis(static_cast<std::size_t>(rows)), inr(vis.size());
  for (auto _ : st) {
    umbra::kernels::visibility_cells(v, depth, cx.data(), cy.data(), rows, cols, 1, vis.data(), inr.data());
    benchmark::DoNotOptimize(vis.data());
  }
  st.SetItemsProcessed(st.iterations() * rows * cols);
}
BENCHMARK(BM_VisibilityCells);

// Depth buffer fill: segments per second.
void BM_DepthAddSegment(benchmark::State& st) {
  PolarView v;
  v.bins = umbra::kernels::bins_for(60.0f, 0.125f);
  std::vector<float> depth(static_cast<std::size_t>(v.bins));
  std::vector<float> seg;
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> u(-50, 50);
  for (int i = 0; i < 1000; ++i) {
    const float x = u(rng), y = u(rng);
    seg.insert(seg.end(), {x, y, x + 4.5f, y + 1.0f});
  }
  for (auto _ : st) {
    umbra::kernels::depth_clear(depth, v);
    for (std::size_t k = 0; k < seg.size(); k += 4)
      umbra::kernels::depth_add_segment(depth, {}, v, seg[k], seg[k + 1], seg[k + 2], seg[k + 3], 0);
    benchmark::DoNotOptimize(depth.data());
  }
  st.SetItemsProcessed(st.iterations() * 1000);
}
BENCHMARK(BM_DepthAddSegment);

// Dilation along s by k rows: cells per second (cols valid bits per row).
void BM_DilateForward(benchmark::State& st) {
  const int rows = 4000, cols = 16, words = 1, k = static_cast<int>(st.range(0));
  std::vector<std::uint64_t> in(rows), out(rows), ov(static_cast<std::size_t>(k));
  std::mt19937_64 rng(3);
  for (auto& w : in) w = rng() & ((1u << cols) - 1);
  for (auto _ : st) {
    umbra::kernels::dilate_forward(in.data(), rows, words, k, out.data(), ov.data());
    benchmark::DoNotOptimize(out.data());
  }
  st.SetItemsProcessed(st.iterations() * rows * cols);
}
BENCHMARK(BM_DilateForward)->Arg(4)->Arg(12)->Arg(40);

// The disc model's sweep over one lane (16 columns of 0.25 m, urban speed,
// 0.1 s): per row the 7 stencil rows, the lateral passes and the floor, on
// rows where every cell is mixed (the worst case: no row is skipped).
constexpr int kSweepRows = 4000, kSweepCols = 16;
constexpr float kSweepCostSPerM = 3.6f / 20.0f / 0.973f, kSweepDtS = 0.1f, kSweepCellM = 0.25f;
constexpr float kSweepFloorS = 0.1f;  // budgets this far below 0 are dropped
constexpr int kSweepSources = umbra::kernels::kChamferSteps;
constexpr auto& kSweepStencil = umbra::kernels::kChamferStencil;
// Per row (cost0, cost1) per stencil step, then the lateral cost.
std::vector<float> sweep_costs() {
  std::vector<float> cost(umbra::kernels::kChamferCoefficients, 0.0f);
  for (int s = 0; s < kSweepSources; ++s)
    cost[2 * s] = kSweepCellM *
                  std::hypot(static_cast<float>(kSweepStencil[s][0]), static_cast<float>(kSweepStencil[s][1])) *
                  kSweepCostSPerM;
  cost[2 * kSweepSources] = kSweepCellM * kSweepCostSPerM;
  return cost;
}
// The engine's path: one kernels::reach_sweep call per lane (rows stay in
// registers from row to row), or reach_sweep_pair for two lanes (the
// engine pairs its lanes: one lane's row runs while the other's waits).
struct SweepLane {
  int cols;
  std::vector<float> v = std::vector<float>(static_cast<std::size_t>(kSweepRows) * cols);
  std::vector<float> scratch = std::vector<float>(2 * static_cast<std::size_t>(cols));
  std::vector<std::uint8_t> kind = std::vector<std::uint8_t>(kSweepRows);
  explicit SweepLane(int columns) : cols(columns) {}
  // New random budgets, every row mixed (not timed).
  void reset(std::mt19937& rng) {
    std::uniform_real_distribution<float> U(-0.3f, 0.0f);
    for (float& b : v) b = U(rng);
    std::fill(kind.begin(), kind.end(), static_cast<std::uint8_t>(umbra::kernels::RowKind::mixed));
  }
  umbra::kernels::ReachSweep sweep(const std::vector<float>& cost) {
    umbra::kernels::ReachSweep s{};
    s.lane = v.data();
    s.kind = kind.data();
    s.cost = cost.data();
    s.cost_stride = 0;  // every row the same costs
    s.rows = s.visit = kSweepRows;
    s.cols = cols;
    s.dir = 1;
    s.add_s = s.top_s = kSweepDtS;
    s.floor_s = -kSweepFloorS;
    return s;
  }
};
void BM_ReachSweep(benchmark::State& st) {
  SweepLane lane(static_cast<int>(st.range(0)));
  const std::vector<float> cost = sweep_costs();
  std::mt19937 rng(5);
  for (auto _ : st) {
    st.PauseTiming();
    lane.reset(rng);
    st.ResumeTiming();
    umbra::kernels::reach_sweep(lane.sweep(cost), lane.scratch.data());
    benchmark::DoNotOptimize(lane.v.data());
  }
  st.SetItemsProcessed(st.iterations() * kSweepRows * lane.cols);
}
// 16 columns: a 4 m lane at 0.25 m; 12: 3 m.
BENCHMARK(BM_ReachSweep)->ArgName("cols")->Arg(kSweepCols)->Arg(12);

// Two such lanes by one reach_sweep_pair call: cells of both per second.
void BM_ReachSweepPair(benchmark::State& st) {
  SweepLane a(static_cast<int>(st.range(0))), b(a.cols);
  const std::vector<float> cost = sweep_costs();
  std::mt19937 rng(5);
  for (auto _ : st) {
    st.PauseTiming();
    a.reset(rng);
    b.reset(rng);
    st.ResumeTiming();
    umbra::kernels::reach_sweep_pair(a.sweep(cost), b.sweep(cost), a.scratch.data(), b.scratch.data());
    benchmark::DoNotOptimize(a.v.data());
    benchmark::DoNotOptimize(b.v.data());
  }
  st.SetItemsProcessed(st.iterations() * 2 * kSweepRows * a.cols);
}
BENCHMARK(BM_ReachSweepPair)->ArgName("cols")->Arg(kSweepCols)->Arg(12);

// The same sweep by one reach_row call per row (sources from memory).
void BM_ReachSweepRows(benchmark::State& st) {
  const int rows = kSweepRows, cols = kSweepCols;
  std::vector<float> v(static_cast<std::size_t>(rows) * cols), scratch(2 * cols);
  const std::vector<float> cost = sweep_costs();
  int offset[kSweepSources];
  for (int s = 0; s < kSweepSources; ++s) offset[s] = kSweepStencil[s][1];
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> U(-0.3f, 0.0f);
  for (auto _ : st) {
    st.PauseTiming();
    for (float& b : v) b = U(rng);
    st.ResumeTiming();
    for (int r = 0; r < rows; ++r) {
      const float* src[kSweepSources];
      for (int s = 0; s < kSweepSources; ++s)
        src[s] =
            r < kSweepStencil[s][0] ? nullptr : v.data() + static_cast<std::size_t>(r - kSweepStencil[s][0]) * cols;
      const umbra::kernels::ReachSources in{src, offset, cost.data(), kSweepSources, cost[2 * kSweepSources]};
      umbra::kernels::reach_row(v.data() + static_cast<std::size_t>(r) * cols, in, cols, kSweepDtS, -kSweepFloorS,
                                kSweepDtS, scratch.data());
    }
    benchmark::DoNotOptimize(v.data());
  }
  st.SetItemsProcessed(st.iterations() * rows * cols);
}
BENCHMARK(BM_ReachSweepRows);

// The same sweep by the plain calls (a dozen per row), for the ratio.
void BM_ReachSweepPlain(benchmark::State& st) {
  const int rows = kSweepRows, cols = kSweepCols;
  const float cost = kSweepCostSPerM, dt = kSweepDtS, h = kSweepCellM;
  std::vector<float> v(static_cast<std::size_t>(rows) * cols), scratch(cols);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> U(-0.3f, 0.0f);
  for (auto _ : st) {
    st.PauseTiming();
    for (float& b : v) b = U(rng);
    st.ResumeTiming();
    for (int r = 0; r < rows; ++r) {
      float* row = v.data() + static_cast<std::size_t>(r) * cols;
      for (int c = 0; c < cols; ++c) row[c] += dt;
      for (const auto& s : kSweepStencil) {
        if (r < s[0]) continue;
        const float len = h * std::hypot(static_cast<float>(s[0]), static_cast<float>(s[1]));
        umbra::kernels::reach_from_row(v.data() + static_cast<std::size_t>(r - s[0]) * cols, row, cols, s[1],
                                       len * cost, 0.0f);
      }
      umbra::kernels::reach_along_row(row, cols, h * cost, scratch.data());
      umbra::kernels::reach_floor(row, cols, -kSweepFloorS, dt);
    }
    benchmark::DoNotOptimize(v.data());
  }
  st.SetItemsProcessed(st.iterations() * rows * cols);
}
BENCHMARK(BM_ReachSweepPlain);

}  // namespace
