// Static occluders: an occupancy grid converted to boundary segments (cells
// per second; Engine::set_occupancy_grid costs this per map update) and a
// point cloud voxelised and converted (points per second); a step's cost
// with a map's segments.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <vector>

#include "umbra/engine.hpp"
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

// Points of a street scene in 100 m x 100 m, as a mapping drive sees it:
// half of the points on the ground (z below 2 cm, under the band: read and
// dropped), 40 % on four facades 15 cm deep (x = 10, 90 and y = 10, 90) from
// 0 to 6 m high, 10 % on 100 poles and bushes (50 cm squares, 0 to 3 m).
std::vector<double> street_cloud(std::size_t n) {
  std::vector<double> xyz;
  xyz.reserve(3 * n);
  Lcg rng;
  for (std::size_t k = 0; k < n; ++k) {
    const double a = rng.next(), b = rng.next(), r = rng.next(), c = rng.next();
    if (r < 0.5) {
      xyz.insert(xyz.end(), {100 * a, 100 * b, 0.02 * c});
    } else if (r < 0.9) {
      const int wall = static_cast<int>(4 * c);
      const double across = (wall % 2 ? 90.0 : 10.0) + 0.15 * rng.next(), along = 100 * a;
      xyz.insert(xyz.end(), {wall < 2 ? across : along, wall < 2 ? along : across, 6 * b});
    } else {
      const int pole = static_cast<int>(100 * c);
      const double px = 15 + 7 * (pole % 10), py = 15 + 7 * (pole / 10);
      xyz.insert(xyz.end(), {px + 0.5 * a, py + 0.5 * b, 3 * rng.next()});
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

// Engine::step on a straight road (100 m x 8 m, 3,200 cells) without (0) and
// with (1) the segments of the 1000 x 1000 map-like grid at 0.1 m laid over
// it (100 m x 100 m): what the static occluders cost every step.
void BM_EngineStepWithGridSegments(benchmark::State& st) {
  Lanelet l;
  l.id = 1;
  l.left_bound = {Vec2(0, 4), Vec2(100, 4)};
  l.right_bound = {Vec2(0, -4), Vec2(100, -4)};
  l.types = {LaneletType::Urban};
  const RoadNetwork net = road_network_from_lanelets({l});
  EngineConfig cfg;
  cfg.threads = 1;
  Engine eng(net, cfg, 0.1, 4);
  if (st.range(0)) {
    const std::vector<std::int8_t> g = map_like_grid(1000);
    eng.set_occupancy_grid(g, 1000, 1000, 0.1, {0, -50}, 0, 65);
  }
  EgoState ego;
  ego.position = Vec2(50, 0);
  int t = 0;
  for (auto _ : st) benchmark::DoNotOptimize(eng.step(t++, ego, {}).visible_area_m2);
  st.counters["segments"] = static_cast<double>(eng.static_segment_count());
}

}  // namespace

BENCHMARK(BM_EngineStepWithGridSegments)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_OccupancyGridSegments)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PointCloudSegments)->Arg(100000)->Unit(benchmark::kMillisecond);
