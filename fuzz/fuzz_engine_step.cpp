// Fuzzes GridOcclusion::step on the bundled T-junction with random ego states
// and random occluders and targets: realistic values near the road, and raw
// bit patterns (NaN, inf, huge, denormal). A step must either reject the ego
// state with InputError (exactly when it is not finite or beyond 1e9 m) or
// return finite, non-negative areas no larger than the road.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>

#include <fuzzer/FuzzedDataProvider.h>

#include "umbra/commonroad.hpp"
#include "umbra/error.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/road_network.hpp"

namespace {
using namespace umbra;

struct World {
  Scenario sc = read_commonroad_file(UMBRA_DEFAULT_SCENARIO);
  RoadNetwork net{sc};
  std::unique_ptr<GridOcclusion> eng;
  double road = 0;
  World() {
    EngineConfig cfg;
    // Coarse (1/64 of the default's cells): a step must take well under a
    // millisecond under the sanitizers for 2,000 executions per second; the
    // step's code paths do not depend on the cell size.
    cfg.resolution_m = 2.0;
    cfg.threads = 1;
    eng = std::make_unique<GridOcclusion>(net, cfg, sc.dt_s, sc.file);
    eng->set_obstacle_capacity(sc.obstacles.size());
    road = eng->road_area_m2();
  }
};

// Near the map (realistic) or any bit pattern.
template <class T>
T value(FuzzedDataProvider& in, double centre, double spread) {
  if (in.ConsumeBool()) {
    T raw;
    auto b = in.ConsumeBytes<std::uint8_t>(sizeof(T));
    b.resize(sizeof(T), 0);
    std::memcpy(&raw, b.data(), sizeof(T));
    return raw;
  }
  return static_cast<T>(centre + spread * (2.0 * in.ConsumeProbability<double>() - 1.0));
}

void fill(FuzzedDataProvider& in, Outlines& o, double cx, double cy, int owners) {
  o.clear();
  const int segs = in.ConsumeIntegralInRange(0, 48), circles = in.ConsumeIntegralInRange(0, 8);
  for (int k = 0; k < segs; ++k) {
    const float ax = value<float>(in, cx, 80), ay = value<float>(in, cy, 80);
    // Mostly short edges, like real obstacles.
    const float bx = in.ConsumeBool() ? ax + value<float>(in, 0, 5) : value<float>(in, cx, 80);
    const float by = in.ConsumeBool() ? ay + value<float>(in, 0, 5) : value<float>(in, cy, 80);
    const std::int32_t owner = in.ConsumeIntegralInRange(-2, owners + 2);
    o.segments.push_back({ax, ay, bx, by, owner});
  }
  for (int k = 0; k < circles; ++k) {
    const float x = value<float>(in, cx, 80), y = value<float>(in, cy, 80), r = value<float>(in, 2, 2);
    const std::int32_t owner = in.ConsumeIntegralInRange(-2, owners + 2);
    o.circles.push_back({x, y, r, owner});
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static World w;
  static Outlines occ, targets;
  FuzzedDataProvider in(data, size);
  w.eng->reset();
  const Vec2 c = 0.5 * (w.net.bounds().lo + w.net.bounds().hi);
  const int owners = static_cast<int>(w.sc.obstacles.size());
  // Two steps reach every path of one (tracking needs a step before it);
  // more only divide the executions per second.
  const int steps = in.ConsumeIntegralInRange(1, 2);
  for (int k = 0; k < steps; ++k) {
    EgoState ego{Vec2(value<double>(in, c.x(), 120), value<double>(in, c.y(), 120)), value<double>(in, 0, 4),
                 value<double>(in, 5, 5)};
    const Vec2 local = ego.position - w.eng->origin();
    const bool ego_ok = std::abs(local.x()) <= 1e9 && std::abs(local.y()) <= 1e9 &&
                        std::isfinite(ego.orientation_rad) && std::isfinite(ego.velocity_mps);
    const Vec2 lc = w.eng->to_local(std::isfinite(ego.position.x() + ego.position.y()) ? ego.position : c);
    fill(in, occ, lc.x(), lc.y(), owners);
    if (in.ConsumeBool()) targets = occ;
    else fill(in, targets, lc.x(), lc.y(), owners);
    const int t = in.ConsumeIntegralInRange(-5, 1000);
    StepResult r;
    try {
      r = w.eng->step(t, ego, occ, targets);
    } catch (const InputError&) {
      if (ego_ok) std::abort();  // a usable ego state was rejected
      continue;
    }
    if (!ego_ok) std::abort();  // an unusable ego state was accepted
    const double eps = 1e-6 * w.road + 1e-6;
    for (double a : {r.visible_area_m2, r.occluded_area_m2, r.occluded_area_all_m2, r.memoryless_occluded_area_m2})
      if (!std::isfinite(a) || a < -eps || a > w.road + eps) std::abort();
    if (r.visible_obstacles < 0 || r.visible_obstacles > owners) std::abort();
  }
  return 0;
}
