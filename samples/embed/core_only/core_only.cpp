// The smallest embedding: a two-lane straight road built in code, a parked
// truck as a box, the ego driving past it for a few steps; prints the
// visible and occluded areas. Needs only umbra::core.
#include <cstdio>
#include <vector>

#include "umbra/engine.hpp"

namespace {

// A straight lanelet from x0 to x1 between y_right and y_left.
umbra::Lanelet straight(umbra::Id id, double x0, double x1, double y_right, double y_left) {
  umbra::Lanelet l;
  l.id = id;
  for (double x : {x0, 0.5 * (x0 + x1), x1}) {
    l.left_bound.emplace_back(x, y_left);
    l.right_bound.emplace_back(x, y_right);
  }
  l.types = {umbra::LaneletType::Urban};
  return l;
}

}  // namespace

int main() {
  umbra::Lanelet right = straight(1, -20, 120, -3.5, 0), left = straight(2, -20, 120, 0, 3.5);
  right.adjacent_left = umbra::LaneletRef{2, true};
  const umbra::RoadNetwork net = umbra::road_network_from_lanelets({right, left}, "core_only");
  umbra::EngineConfig cfg;
  cfg.threads = 1;
  constexpr double kDtS = 0.1;
  umbra::Engine eng(net, cfg, kDtS, /*max_obstacles=*/1);
  umbra::Observation truck;
  truck.slot = 0;
  truck.id = 7;
  truck.type = umbra::AgentType::Truck;
  truck.is_static = true;
  truck.position = umbra::Vec2(30, 1.75);
  truck.length_m = 9.0;
  truck.width_m = 2.5;
  const std::vector<umbra::Observation> obstacles{truck};
  const double speed_mps = 8.0;
  for (int t = 0; t < 10; ++t) {
    const umbra::EgoState ego{umbra::Vec2(speed_mps * kDtS * t, -1.75), 0.0, speed_mps};
    const umbra::StepResult& r = eng.step(t, ego, obstacles);
    std::printf("step %d: visible %.1f m2, occluded %.1f m2 (in range), truck %s\n", t, r.visible_area_m2,
                r.occluded_area_m2, eng.observations()[0].visible ? "seen" : "hidden");
  }
  return 0;
}
