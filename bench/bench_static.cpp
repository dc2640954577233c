// Static occluders: an occupancy grid converted to boundary segments (cells
// per second; Engine::set_occupancy_grid costs this per map update) and a
// point cloud voxelised and converted (points per second).
#include <benchmark/benchmark.h>

#include <cstdint>
#include <vector>

#include "umbra/occupancy_segments.hpp"
#include "umbra/point_cloud.hpp"

namespace {
using namespace umbra;

// Deterministic pseudo-random numbers (a 64-bit LCG), so every run measures
// the same map.
struct Lcg {
  std::uint64_t s = 0x9E3779B97F4A7C15ull;
  double next() {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(s >> 11) / 9007199254740992.0;
  }
};

// A map-like n x n grid: blocks of 40 x 40 cells whose outer walls are 2
// cells thick with a 6-cell door on one side, a quarter of the blocks
// unknown (not mapped), 0.5 % speckle (clutter, sensor noise); free
// elsewhere.
std::vector<std::int8_t> map_like_grid(int n) {
  std::vector<std::int8_t> g(static_cast<std::size_t>(n) * static_cast<std::size_t>(n), 0);
  Lcg rng;
  constexpr int kBlock = 40, kWall = 2, kDoor = 6;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int bi = i / kBlock, bj = j / kBlock, u = i % kBlock, v = j % kBlock;
      std::int8_t& c = g[static_cast<std::size_t>(j) * static_cast<std::size_t>(n) + static_cast<std::size_t>(i)];
      if ((bi * 7 + bj * 3) % 4 == 0) c = -1;
      const bool wall = u < kWall || v < kWall || u >= kBlock - kWall || v >= kBlock - kWall;
      const bool door = v < kWall && u >= kBlock / 2 && u < kBlock / 2 + kDoor;
      if (wall && !door) c = 100;
      if (rng.next() < 0.005) c = 100;
    }
  return g;
}

void BM_OccupancyGridSegments(benchmark::State& st) {
  const int n = static_cast<int>(st.range(0));
  const std::vector<std::int8_t> g = map_like_grid(n);
  std::size_t segs = 0;
  for (auto _ : st) {
    const auto s = occupancy_grid_segments(g, n, n, 0.05, {0, 0}, 0, 65);
    segs = s.size();
    benchmark::DoNotOptimize(s.data());
  }
  st.SetItemsProcessed(st.iterations() * static_cast<std::int64_t>(g.size()));
  st.counters["segments"] = static_cast<double>(segs);
}

// Points of a street scene in 100 m x 100 m: facades (vertical planes along
// x and y every 20 m) sampled from 0 to 6 m high, half of the points on the
// ground (z about 0, below the band: read and dropped), 10 % clutter.
std::vector<double> street_cloud(std::size_t n) {
  std::vector<double> xyz;
  xyz.reserve(3 * n);
  Lcg rng;
  for (std::size_t k = 0; k < n; ++k) {
    const double a = rng.next(), b = rng.next(), r = rng.next();
    if (r < 0.5) {
      xyz.insert(xyz.end(), {100 * a, 100 * b, 0.02 * rng.next()});
    } else if (r < 0.9) {
      const double along = 100 * a, across = 20.0 * static_cast<int>(5 * rng.next()) + 0.3 * rng.next();
      const bool along_x = rng.next() < 0.5;
      xyz.insert(xyz.end(), {along_x ? along : across, along_x ? across : along, 6 * b});
    } else {
      xyz.insert(xyz.end(), {100 * a, 100 * b, 3 * rng.next()});
    }
  }
  return xyz;
}

void BM_PointCloudSegments(benchmark::State& st) {
  const auto n = static_cast<std::size_t>(st.range(0));
  const std::vector<double> xyz = street_cloud(n);
  std::size_t segs = 0;
  for (auto _ : st) {
    const auto s = point_cloud_segments(xyz, PointCloudOptions{});
    segs = s.size();
    benchmark::DoNotOptimize(s.data());
  }
  st.SetItemsProcessed(st.iterations() * static_cast<std::int64_t>(n));
  st.counters["segments"] = static_cast<double>(segs);
}

}  // namespace

BENCHMARK(BM_OccupancyGridSegments)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PointCloudSegments)->Arg(100000)->Unit(benchmark::kMillisecond);
