// The safety assessment on hand-made cases with a known answer (a crossing
// lane hidden behind a truck), obstacle tracking, and the real scenarios.
#include <atomic>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "test_util.hpp"
#include "umbra/commonroad.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/kernels/risk.hpp"
#include "umbra/replay.hpp"
#include "umbra/road_network.hpp"
#include "umbra/route.hpp"
#include "umbra/safety.hpp"

extern std::atomic<long> g_allocations;  // tests/test_grid_occlusion.cpp

namespace umbra {
namespace {

std::string pt(double x, double y) {
  return "<point><x>" + std::to_string(x) + "</x><y>" + std::to_string(y) + "</y></point>";
}

// Lanelet 1: the ego's, along +x, y in [-1.75, 1.75], x in [-40, 40].
// Lanelet 2: a crossing lane along +y at x in [8.25, 11.75], y in [-40, 40].
// A static box (the "truck") at (cx, cy) with its length along y.
std::string crossing_xml(double cx, double cy, double length, double width, const std::string& type = "truck") {
  std::string x = "<?xml version=\"1.0\"?>\n<commonRoad timeStepSize=\"0.1\" commonRoadVersion=\"2020a\">\n";
  x += "<lanelet id=\"1\"><leftBound>" + pt(-40, 1.75) + pt(40, 1.75) + "</leftBound><rightBound>" + pt(-40, -1.75) +
       pt(40, -1.75) + "</rightBound><laneletType>urban</laneletType></lanelet>\n";
  x += "<lanelet id=\"2\"><leftBound>" + pt(8.25, -40) + pt(8.25, 40) + "</leftBound><rightBound>" + pt(11.75, -40) +
       pt(11.75, 40) + "</rightBound><laneletType>urban</laneletType></lanelet>\n";
  if (length > 0)
    x += "<staticObstacle id=\"100\"><type>" + type + "</type><shape><rectangle><length>" + std::to_string(length) +
         "</length><width>" + std::to_string(width) + "</width></rectangle></shape><initialState><position>" +
         pt(cx, cy) +
         "</position><orientation><exact>1.5707963267948966</exact></orientation><time><exact>0</exact></time>"
         "</initialState></staticObstacle>\n";
  return x + "</commonRoad>\n";
}

struct Rig {
  Scenario sc;
  std::unique_ptr<RoadNetwork> net;
  std::unique_ptr<GridOcclusion> eng;
  std::unique_ptr<SafetyModule> safety;
  Outlines occ, targets;
  std::vector<Observation> obs;
  Rig(const std::string& xml, EngineConfig cfg = {}, SafetyConfig scfg = {}, const std::vector<int>& route = {0})
      : sc(read_commonroad_string(xml, "crossing.xml")) {
    net = std::make_unique<RoadNetwork>(sc);
    eng = std::make_unique<GridOcclusion>(*net, cfg, sc.dt_s);
    eng->set_obstacle_capacity(sc.obstacles.size());
    reserve_for(sc, occ);
    reserve_for(sc, targets);
    safety = std::make_unique<SafetyModule>(*eng, scfg, sc.dt_s, std::max<std::size_t>(sc.obstacles.size(), 4));
    safety->set_reference(reference_path(*net, route), route);
  }
  void step(int t, const EgoState& ego, bool obstacles = true) {
    if (obstacles) {
      scenario_occluders(sc, t, eng->origin(), false, occ, targets);
    } else {
      occ.clear();
      targets.clear();
    }
    eng->step(t, ego, occ, targets);
    scenario_observations(sc, t, eng->visible_obstacle(), obs);
    safety->update(t, ego, obs);
  }
  std::vector<Agent> phantoms_on(int lane) const {
    std::vector<Agent> out;
    for (const Agent& a : safety->agents())
      if (a.phantom && a.lane == lane) out.push_back(a);
    return out;
  }
};

const EgoState kEgo{Vec2(-10, 0), 0.0, 8.0};

TEST(Phantoms, CarAndBicycleBehindTheTruckOnTheCrossingLane) {
  Rig rig(crossing_xml(5, -6, 8, 2.5));
  rig.step(0, kEgo);
  const auto ph = rig.phantoms_on(1);
  ASSERT_FALSE(ph.empty());
  bool car = false, bike = false;
  for (const Agent& a : ph) {
    car = car || a.type == AgentType::Car;
    bike = bike || a.type == AgentType::Bicycle;
    EXPECT_NEAR(a.orientation_rad, M_PI / 2, 0.05);  // driving direction of the crossing lane
    EXPECT_GT(a.position.x(), 8.25);
    EXPECT_LT(a.position.x(), 11.75);
    // In the truck's shadow, before the crossing, not inside the truck.
    EXPECT_LT(a.position.y(), -1.75);
    EXPECT_GT(a.position.y(), -20.0);
    EXPECT_FALSE(rig.eng->point_visible(a.position));
    EXPECT_GE(a.time_to_path_s, 0.0);
    EXPECT_GT(a.predictions, 0);
    EXPECT_LE(a.predictions, rig.safety->config().max_predictions_per_agent);
  }
  EXPECT_TRUE(car);
  EXPECT_TRUE(bike);
  // The front of the hidden region: the car sits just below the first visible
  // row; the visible part of the crossing lane begins where the truck's
  // upper silhouette ray (through its corner (3.75, -2)) meets x = 10..11.75.
  for (const Agent& a : ph)
    if (a.type == AgentType::Car) {
      EXPECT_GT(a.position.y(), -2.0 - 2.5 - 2.75 - 1.0);
    }
  // Predictions drive toward the path: y grows along every prediction.
  const Predictions& p = rig.safety->predictions();
  for (int j = 0; j < p.count; ++j) {
    const Agent& a = rig.safety->agents()[static_cast<std::size_t>(p.agent[static_cast<std::size_t>(j)])];
    if (!a.phantom || a.type == AgentType::Pedestrian) continue;
    const std::size_t o = static_cast<std::size_t>(j) * p.steps;
    EXPECT_GT(p.y[o + p.steps - 1], p.y[o] + 5.0);
    EXPECT_NEAR(p.var_xx[o], 0.1, 1e-12);
    EXPECT_NEAR(p.var_xx[o + 30], 0.1 * std::pow(1.05, 30), 1e-12);
  }
}

TrajectoryBatch standing(const std::vector<Vec2>& where, int steps, const std::vector<double>& end_speed = {}) {
  TrajectoryBatch b;
  b.resize(static_cast<int>(where.size()), steps);
  for (std::size_t i = 0; i < where.size(); ++i)
    for (int t = 0; t < steps; ++t) {
      const std::size_t k = i * static_cast<std::size_t>(steps) + static_cast<std::size_t>(t);
      b.x[k] = where[i].x();
      b.y[k] = where[i].y();
      b.velocity_mps[k] = end_speed.empty() ? 0.0 : end_speed[i];
    }
  return b;
}

TEST(Phantoms, RiskHighWhenTheEgoPathMeetsThePhantomAndZeroWhenNot) {
  Rig rig(crossing_xml(5, -6, 8, 2.5));
  rig.step(0, kEgo);
  const int T = rig.safety->horizon_steps();
  // 0: waits in the crossing; 1: stays back where it is.
  TrajectoryBatch b = standing({Vec2(10, 0), Vec2(-10, 0)}, T);
  std::vector<TrajectoryRisk> r(2);
  rig.safety->assess(b, r);
  EXPECT_GT(r[0].max_risk, 0.10);
  EXPECT_FALSE(r[0].passes);
  ASSERT_GE(r[0].worst_agent, 0);
  EXPECT_TRUE(rig.safety->agents()[static_cast<std::size_t>(r[0].worst_agent)].phantom);
  EXPECT_GT(r[0].max_probability, 0.5);
  EXPECT_GT(r[0].max_harm, 0.0);
  EXPECT_EQ(r[1].max_risk, 0.0);
  EXPECT_TRUE(r[1].passes);
  const Selection s = rig.safety->select(b, r);
  EXPECT_EQ(s.index, 1);
  EXPECT_FALSE(s.fallback);
  // Nothing passes: the fallback is the lowest end speed.
  TrajectoryBatch bad = standing({Vec2(10, 0), Vec2(10.5, 0)}, T, {3.0, 1.0});
  std::vector<TrajectoryRisk> rb(2);
  rig.safety->assess(bad, rb);
  ASSERT_FALSE(rb[0].passes);
  ASSERT_FALSE(rb[1].passes);
  const Selection f = rig.safety->select(bad, rb);
  EXPECT_TRUE(f.fallback);
  EXPECT_EQ(f.index, 1);
  // A looser threshold lets the first one pass.
  EXPECT_EQ(rig.safety->select(bad, rb, 1.0, 1.0).index, 0);
}

TEST(Phantoms, NoVehicleWhereTheOccludedSpaceIsTooSmall) {
  Rig rig(crossing_xml(5, -6, 0.4, 0.4, "pillar"));
  rig.step(0, kEgo);
  EXPECT_TRUE(rig.phantoms_on(1).empty());
}

TEST(Phantoms, NoneWhereTheCellsWereSeenEmpty) {
  SafetyConfig s;
  s.max_pedestrians = 0;
  // Without re-initialisation: the paper's per-lane restart would refill the
  // crossing lanelet once its tracked set is empty (GridReach tests that).
  EngineConfig keep;
  keep.reinit = "none";
  Rig tracked(crossing_xml(5, -6, 8, 2.5), keep, s);
  EngineConfig off;
  off.tracking = false;
  Rig memoryless(crossing_xml(5, -6, 8, 2.5), off, s);
  // Step 0 sees the whole crossing lane (the truck is not there yet); from
  // step 1 the truck hides part of it.
  tracked.step(0, kEgo, false);
  memoryless.step(0, kEgo, false);
  EXPECT_TRUE(tracked.phantoms_on(1).empty());
  for (int t = 1; t <= 3; ++t) {
    tracked.step(t, kEgo);
    memoryless.step(t, kEgo);
  }
  EXPECT_TRUE(tracked.phantoms_on(1).empty());
  EXPECT_FALSE(memoryless.phantoms_on(1).empty());
}

TEST(Phantoms, PedestrianBehindTheStaticObstacleWalksToThePath) {
  SafetyConfig s;
  s.max_vehicles = 0;
  Rig rig(crossing_xml(5, -6, 8, 2.5), EngineConfig{}, s);
  rig.step(0, kEgo);
  int peds = 0;
  const Predictions& p = rig.safety->predictions();
  for (const Agent& a : rig.safety->agents()) {
    if (!a.phantom) continue;
    ASSERT_EQ(a.type, AgentType::Pedestrian);
    ++peds;
    EXPECT_FALSE(rig.eng->point_visible(a.position));
    const std::size_t o = static_cast<std::size_t>(a.first_prediction) * p.steps;
    EXPECT_LT(std::fabs(p.y[o + p.steps - 1]), std::fabs(p.y[o]));                   // closer to the path (y = 0)
    EXPECT_NEAR(std::hypot(p.x[o + 10] - p.x[o], p.y[o + 10] - p.y[o]), 1.4, 1e-9);  // 1.4 m/s for 1 s
  }
  EXPECT_GE(peds, 1);
  EXPECT_LE(peds, 3);
}

TEST(TrackedObstacles, FollowTheirLaneletAndAreDroppedAfterTheTimeout) {
  Rig rig(crossing_xml(0, 0, 0, 0));
  Observation car;
  car.slot = 0;
  car.id = 42;
  car.type = AgentType::Car;
  car.position = Vec2(10, -30);
  car.orientation_rad = M_PI / 2;
  car.velocity_mps = 5;
  car.length_m = 4.5;
  car.width_m = 1.8;
  std::vector<Observation> obs{car};
  Outlines none;
  auto step = [&](int t, bool visible) {
    rig.eng->step(t, kEgo, none, none);
    obs[0].visible = visible;
    rig.safety->update(t, kEgo, obs);
  };
  step(0, true);
  EXPECT_EQ(rig.safety->tracked_count(), 0);
  for (int t = 1; t <= 10; ++t) step(t, false);
  ASSERT_EQ(rig.safety->tracked_count(), 1);
  const Agent* a = nullptr;
  for (const Agent& x : rig.safety->agents())
    if (!x.phantom) a = &x;
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(a->id, 42u);
  EXPECT_NEAR(a->unseen_s, 1.0, 1e-9);
  EXPECT_NEAR(a->position.y(), -25.0, 0.05);  // 5 m/s for 1 s along the lanelet
  EXPECT_NEAR(a->position.x(), 10.0, 0.05);
  const Predictions& p = rig.safety->predictions();
  const std::size_t o = static_cast<std::size_t>(a->first_prediction) * p.steps;
  EXPECT_NEAR(p.var_xx[o], 0.1 * std::pow(1.05, 10), 1e-9);  // grown since last seen
  EXPECT_NEAR(p.y[o + 20], -15.0, 0.05);                     // 2 s later: 10 m further
  for (int t = 11; t <= 20; ++t) step(t, false);
  EXPECT_EQ(rig.safety->tracked_count(), 1);  // 2.0 s: still kept
  step(21, false);
  EXPECT_EQ(rig.safety->tracked_count(), 0);  // dropped after 2.0 s
  // Seen again, then hidden: tracked from the new sighting.
  step(22, true);
  EXPECT_EQ(rig.safety->tracked_count(), 0);
  step(23, false);
  EXPECT_EQ(rig.safety->tracked_count(), 1);
}

TEST(Assess, EqualsThePairByPairMaximumAndIsThreadIndependent) {
  EngineConfig one, two;
  one.threads = 1;
  two.threads = 2;
  Rig a(crossing_xml(5, -6, 8, 2.5), one), b(crossing_xml(5, -6, 8, 2.5), two);
  a.step(0, kEgo);
  b.step(0, kEgo);
  ASSERT_EQ(a.safety->agents().size(), b.safety->agents().size());
  for (std::size_t i = 0; i < a.safety->agents().size(); ++i) {
    EXPECT_EQ(a.safety->agents()[i].id, b.safety->agents()[i].id);
    EXPECT_EQ(a.safety->agents()[i].position, b.safety->agents()[i].position);
  }
  const int T = a.safety->horizon_steps(), N = 600;
  TrajectoryBatch batch;
  batch.resize(N, T);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> px(-5, 15), py(-12, 4), ang(-M_PI, M_PI), spd(0, 10);
  for (int i = 0; i < N; ++i) {
    double x = px(rng), y = py(rng), h = ang(rng), v = spd(rng);
    for (int t = 0; t < T; ++t) {
      const std::size_t k = static_cast<std::size_t>(i) * T + t;
      batch.x[k] = x;
      batch.y[k] = y;
      batch.orientation_rad[k] = h;
      batch.velocity_mps[k] = v;
      x += 0.1 * v * std::cos(h);
      y += 0.1 * v * std::sin(h);
    }
  }
  std::vector<TrajectoryRisk> ra(N), rb(N);
  a.safety->assess(batch, ra);
  b.safety->assess(batch, rb);
  // Direct: every pair through the kernel, no prefilter.
  const Predictions& p = a.safety->predictions();
  std::vector<double> c(batch.x.size()), s(batch.x.size());
  for (std::size_t k = 0; k < c.size(); ++k) {
    c[k] = std::cos(batch.orientation_rad[k]);
    s[k] = std::sin(batch.orientation_rad[k]);
  }
  kernels::TrajectoryView tv{N, T, batch.x.data(), batch.y.data(), c.data(), s.data(), batch.velocity_mps.data()};
  kernels::PredictionView pv{p.count,           p.steps,         p.x.data(),       p.y.data(),
                             p.cos_h.data(),    p.sin_h.data(),  p.v.data(),       p.var_xx.data(),
                             p.var_xy.data(),   p.var_yy.data(), p.mass_kg.data(), p.is_protected.data(),
                             p.isotropic.data()};
  kernels::RiskParams rp;
  const SafetyConfig& cfg = a.safety->config();
  rp.half_length_m = 0.5 * (cfg.ego_length_m + cfg.margin_length_m);
  rp.half_width_m = 0.5 * (cfg.ego_width_m + cfg.margin_width_m);
  rp.ego_mass_kg = cfg.ego_mass_kg;
  int risky = 0;
  for (int i = 0; i < N; ++i) {
    double m = 0;
    for (int j = 0; j < p.count; ++j) m = std::max(m, kernels::pair_risk(tv, i, pv, j, rp).max_risk);
    EXPECT_NEAR(ra[static_cast<std::size_t>(i)].max_risk, m, 1e-12);
    EXPECT_EQ(ra[static_cast<std::size_t>(i)].max_risk, rb[static_cast<std::size_t>(i)].max_risk);
    EXPECT_EQ(ra[static_cast<std::size_t>(i)].worst_agent, rb[static_cast<std::size_t>(i)].worst_agent);
    risky += m > 0.01;
  }
  EXPECT_GT(risky, 10);
}

TEST(Assess, BudgetIsEnforced) {
  SafetyConfig s;
  s.max_trajectories = 4;
  Rig rig(crossing_xml(5, -6, 8, 2.5), EngineConfig{}, s);
  rig.step(0, kEgo);
  TrajectoryBatch b = standing({Vec2(0, 0), Vec2(0, 0), Vec2(0, 0), Vec2(0, 0), Vec2(0, 0)}, 31);
  std::vector<TrajectoryRisk> r(5);
  EXPECT_THROW(rig.safety->assess(b, r), std::length_error);
}

TEST(Safety, SteadyStateAllocatesNothing) {
  Rig rig(crossing_xml(5, -6, 8, 2.5));
  const int T = rig.safety->horizon_steps();
  TrajectoryBatch b = standing({Vec2(10, 0), Vec2(-10, 0), Vec2(0, 0)}, T);
  std::vector<TrajectoryRisk> r(3);
  for (int t = 0; t < 5; ++t) {
    rig.step(t, EgoState{Vec2(-10 + 0.1 * t, 0), 0, 8});
    rig.safety->assess(b, r);
  }
  const long before = g_allocations.load();
  for (int t = 5; t < 40; ++t) {
    rig.step(t, EgoState{Vec2(-10 + 0.1 * t, 0), 0, 8});
    rig.safety->assess(b, r);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_GT(rig.safety->phantom_count(), 0);
}

// The paper's T-junction and the bundled one: phantoms appear, only in
// occluded cells, within the caps, and the same on a second run.
TEST(Safety, RealScenariosSpawnPhantomsInOccludedCells) {
  UMBRA_REQUIRE_SHARED();
  for (const std::string& file : {test::tjunction(), test::default_scenario()}) {
    const Scenario sc = read_commonroad_file(file);
    const RoadNetwork net(sc);
    const Route route = plan_route(net, sc.planning_problems.at(0), file);
    GridOcclusion eng(net, EngineConfig{}, sc.dt_s);
    eng.set_obstacle_capacity(sc.obstacles.size());
    SafetyModule safety(eng, SafetyConfig{}, sc.dt_s, sc.obstacles.size());
    safety.set_reference(route.reference, route.lanes);
    Outlines occ, targets;
    std::vector<Observation> obs;
    const PlanningProblem& pp = sc.planning_problems.at(0);
    const EgoState ego{*pp.initial_state.position, pp.initial_state.orientation_rad->mid(),
                       std::max(1.0, pp.initial_state.velocity_mps ? pp.initial_state.velocity_mps->mid() : 0.0)};
    int most = 0;
    for (int t = 0; t < 10; ++t) {
      scenario_occluders(sc, t, eng.origin(), false, occ, targets);
      eng.step(t, ego, occ, targets);
      scenario_observations(sc, t, eng.visible_obstacle(), obs);
      safety.update(t, ego, obs);
      int veh = 0, ped = 0;
      for (const Agent& a : safety.agents()) {
        if (!a.phantom) continue;
        EXPECT_FALSE(eng.point_visible(a.position)) << file;
        (a.type == AgentType::Pedestrian ? ped : veh)++;
      }
      EXPECT_LE(veh, 4);
      EXPECT_LE(ped, 3);
      most = std::max(most, veh + ped);
    }
    EXPECT_GT(most, 0) << file;
  }
}

}  // namespace
}  // namespace umbra
