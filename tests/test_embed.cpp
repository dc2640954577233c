// The embedding API (umbra/engine.hpp): road networks built in code, boxes
// as occluders, the Engine facade against the lower-level path it wraps,
// cell lists, error cases and allocation-free steps.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "test_util.hpp"
#include "umbra/commonroad.hpp"
#include "umbra/engine.hpp"
#include "umbra/error.hpp"
#include "umbra/replay.hpp"
#include "umbra/route.hpp"

#include "alloc_count.hpp"

namespace umbra {
namespace {

// A straight lanelet along +x from x0 to x1, |y| <= half_width.
Lanelet straight(Id id, double x0, double x1, double half_width, std::vector<Id> successors = {}) {
  Lanelet l;
  l.id = id;
  l.left_bound = {Vec2(x0, half_width), Vec2(x1, half_width)};
  l.right_bound = {Vec2(x0, -half_width), Vec2(x1, -half_width)};
  l.successors = std::move(successors);
  l.types = {LaneletType::Urban};
  return l;
}

Observation box(int slot, double x, double y, double heading, double length, double width) {
  Observation o;
  o.slot = slot;
  o.id = 100 + slot;
  o.position = Vec2(x, y);
  o.orientation_rad = heading;
  o.length_m = length;
  o.width_m = width;
  return o;
}

TEST(Embed, RoadFromLaneletsSeesTheWholeLaneInRange) {
  // 40 m x 4 m in two linked lanelets, ego in the middle, nothing in the way:
  // every cell centre is within 60 m, so the visible area is the lane's.
  const RoadNetwork net = road_network_from_lanelets({straight(1, -20, 0, 2, {2}), straight(2, 0, 20, 2)});
  ASSERT_EQ(net.size(), 2u);
  EXPECT_EQ(net.lane(1).predecessors, std::vector<int>{0});  // made symmetric
  Engine eng(net, EngineConfig{}, 0.1, 4);
  EgoState ego;
  const StepResult& r = eng.step(0, ego, {});
  EXPECT_NEAR(r.visible_area_m2, 160.0, 0.5);
  EXPECT_NEAR(r.occluded_area_all_m2, 0.0, 1e-9);
}

TEST(Embed, RoadFromLaneletsRejectsBadLinksWithAMessage) {
  try {
    road_network_from_lanelets({straight(1, 0, 10, 2, {7})}, "my_map");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "my_map: lanelet 1: successor 7 is not a lanelet");
  }
  EXPECT_THROW(road_network_from_lanelets({straight(1, 0, 10, 2), straight(1, 10, 20, 2)}), InputError);
  Lanelet l = straight(3, 0, 10, 2);
  l.right_bound.pop_back();
  EXPECT_THROW(road_network_from_lanelets({l}), InputError);
}

TEST(Embed, BoxAheadCastsAShadowAndHidesWhatIsBehindIt) {
  // Lane 100 m x 4 m; a 2 m x 4 m box across the lane 10 m ahead blocks it;
  // a car 30 m ahead is hidden, the cells between are visible.
  const RoadNetwork net = road_network_from_lanelets({straight(1, -10, 90, 2)});
  Engine eng(net, EngineConfig{}, 0.1, 4);
  EgoState ego;
  ego.velocity_mps = 5;
  const std::vector<Observation> obs = {box(0, 10, 0, 0, 2, 4.2), box(2, 30, 0, 0, 4.5, 1.8)};
  const StepResult& r = eng.step(0, ego, obs);
  ASSERT_EQ(eng.observations().size(), 2u);
  EXPECT_TRUE(eng.observations()[0].visible);
  EXPECT_FALSE(eng.observations()[1].visible);
  EXPECT_EQ(r.visible_obstacles, 1);
  std::vector<std::uint32_t> vis, occ;
  eng.cells(Engine::Cells::Visible, vis);
  eng.cells(Engine::Cells::Occluded, occ);
  const GridOcclusion& g = eng.grid();
  const Vec2 o = g.origin();
  double vis_weight = 0, occ_min_x = 1e9;
  for (std::uint32_t c : vis) {
    vis_weight += g.cell_weight()[c];
    EXPECT_LT(g.cell_x()[c] + o.x(), 10.0);  // nothing behind the box is seen
  }
  for (std::uint32_t c : occ) occ_min_x = std::min(occ_min_x, g.cell_x()[c] + o.x());
  EXPECT_NEAR(vis_weight, r.visible_area_m2, 1e-3 * r.visible_area_m2);
  EXPECT_NEAR(r.visible_area_m2, 19.0 * 4.0, 1.5);  // x in [-10, 9]: up to the box's near face
  EXPECT_GT(occ_min_x, 9.0);
  // Visible and occluded are disjoint.
  std::sort(vis.begin(), vis.end());
  for (std::uint32_t c : occ) EXPECT_FALSE(std::binary_search(vis.begin(), vis.end(), c));
}

TEST(Embed, EngineMatchesGridOcclusionWithScenarioOutlines) {
  // The bundled T-junction: its obstacles as boxes through Engine, against
  // GridOcclusion fed by scenario_occluders(); same areas and visibility.
  // Engine takes boxes only: the scenario's other shapes are left out of both.
  Scenario sc = read_commonroad_file(test::default_scenario());
  std::erase_if(sc.obstacles, [](const Obstacle& ob) {
    return ob.shape.size() != 1 || ob.shape.front().kind != ShapePrimitive::Kind::Rectangle;
  });
  ASSERT_GE(sc.obstacles.size(), 2u);
  const RoadNetwork net(sc);
  const Route route = plan_route(net, sc.planning_problems.front(), sc.file);
  EngineConfig cfg;
  Engine eng(net, cfg, sc.dt_s, sc.obstacles.size());
  GridOcclusion ref(net, cfg, sc.dt_s);
  ref.set_obstacle_capacity(sc.obstacles.size());
  Outlines occ, targets;
  reserve_for(sc, occ);
  reserve_for(sc, targets);
  std::vector<Observation> obs;
  int compared = 0;
  for (int t = 0; t < 40; ++t) {
    const double s = 7.0 * 0.1 * t;
    EgoState ego;
    ego.position = route.reference.point(s);
    ego.orientation_rad = route.reference.heading(s);
    ego.velocity_mps = 7.0;
    obs.clear();
    for (std::size_t i = 0; i < sc.obstacles.size(); ++i) {
      const Obstacle& ob = sc.obstacles[i];
      const auto pose = ob.pose_at(t);
      if (!pose) continue;
      const ShapePrimitive& p = ob.shape.front();
      ASSERT_NEAR(p.center.norm(), 0.0, 1e-12);
      Observation o = box(static_cast<int>(i), pose->position.x(), pose->position.y(),
                          pose->orientation_rad + p.orientation_rad, p.length_m, p.width_m);
      o.type = agent_type_of(ob.type);
      obs.push_back(o);
    }
    const StepResult a = eng.step(t, ego, obs);
    scenario_occluders(sc, t, ref.origin(), cfg.bicycles_occlude, occ, targets);
    const StepResult b = ref.step(t, ego, occ, targets);
    // Boxes are rebuilt from centre and heading here, so corners may differ
    // in the last float bit from the scenario path: allow a cell or two.
    EXPECT_NEAR(a.visible_area_m2, b.visible_area_m2, 0.15) << "step " << t;
    EXPECT_NEAR(a.occluded_area_all_m2, b.occluded_area_all_m2, 0.15) << "step " << t;
    EXPECT_EQ(a.visible_obstacles, b.visible_obstacles) << "step " << t;
    ++compared;
  }
  EXPECT_EQ(compared, 40);
}

TEST(Embed, StepRejectsTooManyObstaclesAndBadSlots) {
  const RoadNetwork net = road_network_from_lanelets({straight(1, 0, 50, 2)});
  Engine eng(net, EngineConfig{}, 0.1, 2);
  EgoState ego;
  ego.position = Vec2(5, 0);
  const std::vector<Observation> three = {box(0, 20, 0, 0, 4, 2), box(1, 30, 0, 0, 4, 2), box(1, 40, 0, 0, 4, 2)};
  EXPECT_THROW(eng.step(0, ego, three), std::length_error);
  const std::vector<Observation> bad_slot = {box(2, 20, 0, 0, 4, 2)};
  EXPECT_THROW(eng.step(0, ego, bad_slot), std::length_error);
  ego.position = Vec2(std::nan(""), 0);
  EXPECT_THROW(eng.step(0, ego, {}), InputError);
}

TEST(Embed, StepAndAssessAllocateNothingInSteadyState) {
  const Scenario sc = read_commonroad_file(test::default_scenario());
  const RoadNetwork net(sc);
  const Route route = plan_route(net, sc.planning_problems.front(), sc.file);
  for (int threads : {1, 2}) {
    EngineConfig cfg;
    cfg.threads = threads;
    Engine eng(net, cfg, sc.dt_s, 8);
    eng.set_reference(route);
    std::vector<Observation> obs(8);
    TrajectoryBatch batch;
    batch.resize(16, eng.safety().horizon_steps());
    std::vector<TrajectoryRisk> risks(16);
    long during = 0;
    for (int t = 0; t < 30; ++t) {
      const double s = 7.0 * 0.1 * t;
      EgoState ego;
      ego.position = route.reference.point(s);
      ego.orientation_rad = route.reference.heading(s);
      ego.velocity_mps = 7.0;
      for (int k = 0; k < 8; ++k) obs[static_cast<std::size_t>(k)] = box(k, -20 + 6.0 * k + 0.5 * t, 5.0, 0, 4.5, 1.8);
      for (std::size_t j = 0; j < batch.x.size(); ++j) {
        const double sj = s + 0.1 * static_cast<double>(j % static_cast<std::size_t>(batch.steps)) * 7.0;
        const Vec2 p = route.reference.point(sj);
        batch.x[j] = p.x();
        batch.y[j] = p.y();
        batch.orientation_rad[j] = route.reference.heading(sj);
        batch.velocity_mps[j] = 7.0;
      }
      const long before = g_allocations.load();
      eng.step(t, ego, obs);
      eng.assess(batch, risks);
      if (t > 0) during += g_allocations.load() - before;
    }
    EXPECT_EQ(during, 0) << threads << " threads";
  }
}

}  // namespace
}  // namespace umbra
