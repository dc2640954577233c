// Replay (engine/replay) and the OcclusionModel contract that both models
// share: the pipeline equals the hand-wired steps it replaces, allocates
// nothing for the grid in steady state, and both models check the ego and
// skip unusable outlines the same way.
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "test_util.hpp"
#include "umbra/commonroad.hpp"
#include "umbra/ego_path.hpp"
#include "umbra/error.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/polygon_occlusion.hpp"
#include "umbra/replay.hpp"
#include "umbra/road_network.hpp"
#include "umbra/safety.hpp"

#include "alloc_count.hpp"

namespace umbra {
namespace {

// The bundled T-junction: a parked truck, a crossing car, a planning problem.
struct Rig {
  Scenario sc = read_commonroad_file(test::default_scenario());
  RoadNetwork net{sc};
  EgoPath ego = ego_along_route(sc, net);
};

TEST(Replay, EqualsTheHandWiredPipeline) {
  Rig r;
  EngineConfig cfg;
  cfg.threads = 1;
  GridOcclusion a(r.net, cfg, r.sc.dt_s), b(r.net, cfg, r.sc.dt_s);
  SafetyModule sa(a, cfg.safety, r.sc.dt_s, r.sc.obstacles.size()), sb(b, cfg.safety, r.sc.dt_s, r.sc.obstacles.size());
  const ReferencePath ref = ego_reference(r.sc, r.net, r.ego, true);
  sa.set_reference(ref.frame, ref.lanes);
  sb.set_reference(ref.frame, ref.lanes);
  Replay replay(r.sc, a, &sa);
  b.set_obstacle_capacity(r.sc.obstacles.size());
  Outlines occ, targets;
  std::vector<Observation> obs;
  int seen = 0, phantoms = 0;
  for (std::size_t k = 0; k < r.ego.states.size() && k < 80; ++k) {
    const int t = r.ego.steps[k];
    const StepResult& got = replay.step(t, r.ego.states[k]);
    scenario_occluders(r.sc, t, b.origin(), cfg.bicycles_occlude, occ, targets);
    const StepResult want = b.step(t, r.ego.states[k], occ, targets);
    scenario_observations(r.sc, t, b.visible_obstacle(), obs);
    sb.update(t, r.ego.states[k], obs);
    ASSERT_EQ(got.visible_area_m2, want.visible_area_m2) << t;
    ASSERT_EQ(got.occluded_area_m2, want.occluded_area_m2) << t;
    ASSERT_EQ(got.occluded_area_all_m2, want.occluded_area_all_m2) << t;
    ASSERT_EQ(got.visible_obstacles, want.visible_obstacles) << t;
    ASSERT_EQ(replay.observations().size(), obs.size());
    for (std::size_t i = 0; i < obs.size(); ++i) ASSERT_EQ(replay.observations()[i].visible, obs[i].visible) << t;
    ASSERT_EQ(sa.phantom_count(), sb.phantom_count()) << t;
    ASSERT_EQ(sa.tracked_count(), sb.tracked_count()) << t;
    seen += got.visible_obstacles;
    phantoms += sa.phantom_count();
  }
  // The comparison must have covered visible obstacles and phantoms.
  EXPECT_GT(seen, 0);
  EXPECT_GT(phantoms, 0);
}

TEST(Replay, GridStepAllocatesNothingInSteadyState) {
  Rig r;
  EngineConfig cfg;
  cfg.threads = 1;
  GridOcclusion model(r.net, cfg, r.sc.dt_s);
  SafetyModule safety(model, cfg.safety, r.sc.dt_s, r.sc.obstacles.size());
  const ReferencePath ref = ego_reference(r.sc, r.net, r.ego, true);
  safety.set_reference(ref.frame, ref.lanes);
  Replay replay(r.sc, model, &safety);
  constexpr std::size_t kWarmup = 5, kSteps = 40;
  ASSERT_GT(r.ego.states.size(), kWarmup + kSteps);
  for (std::size_t k = 0; k < kWarmup; ++k) replay.step(r.ego.steps[k], r.ego.states[k]);
  const long before = g_allocations.load();
  for (std::size_t k = kWarmup; k < kWarmup + kSteps; ++k) replay.step(r.ego.steps[k], r.ego.states[k]);
  EXPECT_EQ(g_allocations.load() - before, 0);
}

// The grid and the polygon model on the rig's network, one thread each.
std::vector<std::unique_ptr<OcclusionModel>> both_models(const Rig& r) {
  EngineConfig cfg;
  cfg.threads = 1;
  std::vector<std::unique_ptr<OcclusionModel>> models;
  models.push_back(std::make_unique<GridOcclusion>(r.net, cfg, r.sc.dt_s, "t.xml"));
  models.push_back(std::make_unique<PolygonOcclusion>(r.net, cfg, r.sc.dt_s, "t.xml"));
  return models;
}

// Both models through the interface: the same ego check (message and type),
// and outlines that bound no region are skipped, not errors.
TEST(OcclusionModel, BothModelsCheckTheEgoAndSkipUnusableOutlines) {
  Rig r;
  std::vector<std::unique_ptr<OcclusionModel>> models = both_models(r);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  Outlines none, bad;
  bad.segments.push_back({nan, 0, 1, 1, 0});
  bad.circles.push_back({0, 0, -1, 0});
  const EgoState ego = r.ego.states.front();
  for (auto& m : models) {
    m->set_obstacle_capacity(1);
    try {
      m->step(0, EgoState{Vec2(std::nan(""), 0), 0, 0}, none, none);
      ADD_FAILURE() << m->variant() << " accepted a NaN ego";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("t.xml: step 0: ego state"), std::string::npos) << e.what();
    }
    const StepResult clean = m->step(0, ego, none, none);
    m->reset();
    const StepResult skipped = m->step(0, ego, bad, bad);
    EXPECT_EQ(skipped.visible_area_m2, clean.visible_area_m2) << m->variant();
    EXPECT_EQ(skipped.visible_obstacles, 0) << m->variant();
    EXPECT_GT(clean.visible_area_m2, 0) << m->variant();
  }
  EXPECT_STREQ(models[0]->variant(), "grid");
  EXPECT_STREQ(models[1]->variant(), "polygon");
  EXPECT_EQ(models[0]->origin(), models[1]->origin());  // one Outlines feeds both
  EXPECT_GT(models[0]->cell_count(), 0u);
  EXPECT_EQ(models[1]->cell_count(), 0u);
}

// cadence_steps K: the module runs every K-th step from the first one given;
// in between the replay returns the last result unchanged.
TEST(Replay, CadenceRunsEveryKthStepAndHoldsTheResult) {
  Rig r;
  EngineConfig cfg;
  cfg.cadence_steps = 3;
  GridOcclusion g(r.net, cfg, r.sc.dt_s);
  Replay replay(r.sc, g);
  for (int k = 0; k < 9; ++k) {
    const int t = r.ego.steps[static_cast<std::size_t>(k)];
    const StepResult res = replay.step(t, r.ego.states[static_cast<std::size_t>(k)]);
    EXPECT_EQ(replay.ran(), k % 3 == 0) << k;
    EXPECT_EQ(res.step, t - k % 3) << k;  // the result of the last module step
  }
}

// A sensor inside an obstacle's footprint (a replayed ego overlapping it): that
// obstacle occludes nothing, is reported, and counts as seen, in both models;
// a box beside the ego still occludes; an open outline (one wall segment
// across the ray) is never taken for a footprint.
TEST(OcclusionModel, AnOccluderThatHoldsTheSensorOccludesNothing) {
  Rig r;
  std::vector<std::unique_ptr<OcclusionModel>> models = both_models(r);
  const EgoState ego = r.ego.states.front();
  for (auto& m : models) {
    m->set_obstacle_capacity(3);
    Outlines none, around, beside, wall;
    add_box(around, m->origin(), ego.position, 0.3, 4.8, 2.0, 1);
    add_box(beside, m->origin(), ego.position + Vec2(6, 0), 0.0, 4.8, 2.0, 2);
    const Vec2 w0 = m->to_local(ego.position + Vec2(8, -3)), w1 = m->to_local(ego.position + Vec2(8, 3));
    wall.segments.push_back({static_cast<float>(w0.x()), static_cast<float>(w0.y()), static_cast<float>(w1.x()),
                             static_cast<float>(w1.y()), 0});
    const StepResult clean = m->step(0, ego, none, none);
    m->reset();
    const StepResult inside = m->step(0, ego, around, around);
    EXPECT_EQ(inside.sensor_inside, 1) << m->variant();
    EXPECT_EQ(inside.visible_area_m2, clean.visible_area_m2) << m->variant();
    EXPECT_TRUE(m->visible_obstacle()[1]) << m->variant();
    m->reset();
    const StepResult near = m->step(0, ego, beside, beside);
    EXPECT_EQ(near.sensor_inside, -1) << m->variant();
    EXPECT_LT(near.visible_area_m2, clean.visible_area_m2 - 1.0) << m->variant();
    m->reset();
    const StepResult open = m->step(0, ego, wall, none);
    EXPECT_EQ(open.sensor_inside, -1) << m->variant();
    EXPECT_LT(open.visible_area_m2, clean.visible_area_m2 - 1.0) << m->variant();
  }
}

}  // namespace
}  // namespace umbra
