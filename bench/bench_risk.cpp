// Risk of a batch of candidate trajectories against agent predictions
// (RiskAssessor::assess): N trajectories x T steps against M predictions, on
// 1 and 2 threads. items/s counts (trajectory, prediction, step) triples.
//
//   BM_Assess/N/M/T/threads      a fan of Frenet-like candidates from the ego
//                                and predictions scattered around it (the
//                                bounding-box prefilter skips far pairs)
//   BM_AssessDense/N/M/T/threads every pair within reach: the worst case
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "umbra/risk.hpp"

namespace {
using namespace umbra;

TrajectoryBatch fan(int n, int steps) {
  TrajectoryBatch b;
  b.resize(n, steps);
  for (int i = 0; i < n; ++i) {
    // Lateral offsets in [-3, 3] m, end speeds in [0, 12] m/s.
    const double d = -3.0 + 6.0 * (i % 13) / 12.0, v_end = 12.0 * (i / 13 % 20) / 19.0, v0 = 8.0;
    double x = 0, v = v0;
    for (int t = 0; t < steps; ++t) {
      const std::size_t k = static_cast<std::size_t>(i) * steps + t;
      const double f = static_cast<double>(t) / std::max(1, steps - 1);
      b.x[k] = x;
      b.y[k] = d * (3 * f * f - 2 * f * f * f);
      b.orientation_rad[k] = std::atan2(d * (6 * f - 6 * f * f) / std::max(1.0, v0 * 0.1 * steps), 1.0);
      b.velocity_mps[k] = v;
      v = v0 + (v_end - v0) * f;
      x += 0.1 * v;
    }
  }
  return b;
}

Predictions scattered(int m, int steps, bool dense) {
  Predictions p;
  p.count = m;
  p.steps = steps;
  const std::size_t n = static_cast<std::size_t>(m) * steps;
  for (auto* v : {&p.x, &p.y, &p.cos_h, &p.sin_h, &p.v, &p.var_xx, &p.var_xy, &p.var_yy}) v->assign(n, 0.0);
  p.mass_kg.assign(static_cast<std::size_t>(m), 1500);
  p.is_protected.assign(static_cast<std::size_t>(m), 1);
  p.isotropic.assign(static_cast<std::size_t>(m), 1);
  p.agent.assign(static_cast<std::size_t>(m), 0);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> px(dense ? 0.0 : -40.0, dense ? 20.0 : 60.0),
      py(dense ? -4.0 : -40.0, dense ? 4.0 : 40.0), ang(-M_PI, M_PI), spd(0, dense ? 1.0 : 10.0);
  for (int j = 0; j < m; ++j) {
    p.mass_kg[static_cast<std::size_t>(j)] = j % 3 == 0 ? 75.0 : 1500.0;
    p.is_protected[static_cast<std::size_t>(j)] = j % 3 != 0;
    p.agent[static_cast<std::size_t>(j)] = j;
    double x = px(rng), y = py(rng);
    const double h = ang(rng), v = spd(rng);
    for (int t = 0; t < steps; ++t) {
      const std::size_t k = static_cast<std::size_t>(j) * steps + t;
      p.x[k] = x;
      p.y[k] = y;
      p.cos_h[k] = std::cos(h);
      p.sin_h[k] = std::sin(h);
      p.v[k] = v;
      p.var_xx[k] = p.var_yy[k] = 0.1 * std::pow(1.05, t);
      x += 0.1 * v * std::cos(h);
      y += 0.1 * v * std::sin(h);
    }
  }
  return p;
}

void run(benchmark::State& st, bool dense) {
  const int n = static_cast<int>(st.range(0)), m = static_cast<int>(st.range(1)), steps = static_cast<int>(st.range(2)),
            threads = static_cast<int>(st.range(3));
  SafetyConfig cfg;
  cfg.max_trajectories = n;
  RiskAssessor assessor(cfg, threads);
  const TrajectoryBatch batch = fan(n, steps);
  const Predictions pred = scattered(m, steps, dense);
  std::vector<TrajectoryRisk> out(static_cast<std::size_t>(n));
  for (auto _ : st) {
    assessor.assess(batch, pred, out);
    benchmark::DoNotOptimize(out.data());
  }
  int rejected = 0;
  for (const TrajectoryRisk& r : out) rejected += !r.passes;
  st.counters["rejected"] = rejected;
  st.SetItemsProcessed(st.iterations() * static_cast<long>(n) * m * steps);
}

void BM_Assess(benchmark::State& st) { run(st, false); }
void BM_AssessDense(benchmark::State& st) { run(st, true); }

void args(benchmark::internal::Benchmark* b) {
  for (int threads : {1, 2}) {
    b->Args({1000, 30, 30, threads});
    b->Args({250, 30, 30, threads});
    b->Args({4000, 30, 30, threads});
    b->Args({1000, 10, 30, threads});
    b->Args({1000, 90, 30, threads});
    b->Args({1000, 30, 60, threads});
  }
  b->ArgNames({"N", "M", "T", "threads"})->Unit(benchmark::kMicrosecond)->UseRealTime();
}
BENCHMARK(BM_Assess)->Apply(args);
BENCHMARK(BM_AssessDense)->Apply(args);

}  // namespace
