// The safety assessment on hand-made cases with a known answer (a crossing
// lane hidden behind a truck), obstacle tracking, and the real scenarios.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "test_util.hpp"
#include "umbra/commonroad.hpp"
#include "umbra/config.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/kernels/risk.hpp"
#include "umbra/replay.hpp"
#include "umbra/road_network.hpp"
#include "umbra/route.hpp"
#include "umbra/safety.hpp"

#include "alloc_count.hpp"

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
    // Predicted with the body scaled by (1.2, 1.3): a car weighs what 5.76 x 2.6 m weighs.
    if (a.type == AgentType::Car)
      EXPECT_NEAR(p.mass_kg[static_cast<std::size_t>(j)], -1333.5 + 526.9 * std::pow(4.8 * 1.2 * 2.0 * 1.3, 0.8), 1e-9);
    if (a.type == AgentType::Bicycle) EXPECT_EQ(p.mass_kg[static_cast<std::size_t>(j)], 90.0);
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

// The same obstacle (x in [3.75, 6.25], y in [-10, -2]), seen by one sensor
// mounted 12 m ahead of the ego, at world (2, 0): the pedestrians stand in
// the obstacle's shadow as that sensor sees it (between the bearings of its
// silhouette corners (6.25, -2) and (3.75, -10)), hidden from it.
TEST(Phantoms, PedestrianBehindTheStaticObstacleAsTheMountedSensorSeesIt) {
  SafetyConfig s;
  s.max_vehicles = 0;
  EngineConfig cfg;
  cfg.sensors = {{12.0, 0.0, 0.0, 60.0, 360.0}};
  Rig rig(crossing_xml(5, -6, 8, 2.5), cfg, s);
  rig.step(0, kEgo);
  ASSERT_EQ(rig.eng->sensor_poses().size(), 1u);
  const Vec2 eye = rig.eng->sensor_poses()[0].position;
  EXPECT_NEAR(eye.x(), 2.0, 1e-12);
  int peds = 0;
  for (const Agent& a : rig.safety->agents()) {
    if (!a.phantom) continue;
    ++peds;
    EXPECT_FALSE(rig.eng->point_visible(a.position));
    const Vec2 d = a.position - eye;
    const double bearing = std::atan2(d.y(), d.x());
    EXPECT_GT(bearing, std::atan2(-10.0, 1.75));
    EXPECT_LT(bearing, std::atan2(-2.0, 4.25));
    EXPECT_GT(d.norm(), std::hypot(4.25, 2.0));
  }
  EXPECT_GE(peds, 1);
}

// A car on the crossing lane, 36 m from kEgo, driving along it (+y) at 5 m/s.
Observation crossing_car() {
  Observation car;
  car.slot = 0;
  car.id = 42;
  car.type = AgentType::Car;
  car.position = Vec2(10, -30);
  car.orientation_rad = M_PI / 2;
  car.velocity_mps = 5;
  car.length_m = 4.5;
  car.width_m = 1.8;
  return car;
}

TEST(TrackedObstacles, FollowTheirLaneletAndAreDroppedAfterTheTimeout) {
  Rig rig(crossing_xml(0, 0, 0, 0));
  const Observation car = crossing_car();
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

// drop_tracks_in_view: a car last seen 36 m away in open view is gone as
// soon as the sensor sees every place it could have reached; behind a truck
// (the sight line from the ego to it crosses the truck) it stays tracked.
TEST(TrackedObstacles, DroppedInViewOnlyWhenEveryPlaceItCouldReachIsSeen) {
  const Observation car = crossing_car();
  // Steps 0 (seen) to last (not seen); the tracked count after each.
  auto tracked = [&](const std::string& xml, bool drop, int last) {
    SafetyConfig scfg;
    scfg.drop_tracks_in_view = drop;
    Rig rig(xml, {}, scfg);
    std::vector<Observation> obs{car};
    std::vector<int> counts;
    for (int t = 0; t <= last; ++t) {
      scenario_occluders(rig.sc, t, rig.eng->origin(), false, rig.occ, rig.targets);
      rig.eng->step(t, kEgo, rig.occ, rig.targets);
      obs[0].visible = t == 0;
      rig.safety->update(t, kEgo, obs);
      counts.push_back(rig.safety->tracked_count());
    }
    return counts;
  };
  const std::string open = crossing_xml(0, 0, 0, 0), behind_truck = crossing_xml(0, -15, 8, 3);
  EXPECT_EQ(tracked(open, false, 3), (std::vector<int>{0, 1, 1, 1}));
  EXPECT_EQ(tracked(open, true, 3), (std::vector<int>{0, 0, 0, 0}));
  std::vector<int> kept(21, 1);  // seen at step 0, tracked 2 s after
  kept[0] = 0;
  EXPECT_EQ(tracked(behind_truck, true, 20), kept);
  // A box beside the sight line: the car's centre stays in view, but places
  // it could have reached within 0.1 s lie in the box's shadow.
  const std::string beside = crossing_xml(0.5, -13.5, 2, 1);
  EXPECT_EQ(tracked(beside, true, 20), kept);
  {
    Rig rig(beside);
    scenario_occluders(rig.sc, 0, rig.eng->origin(), false, rig.occ, rig.targets);
    rig.eng->step(0, kEgo, rig.occ, rig.targets);
    EXPECT_TRUE(rig.eng->point_visible(car.position));
    EXPECT_TRUE(rig.eng->disc_in_view(car.position, 0.05));
    EXPECT_FALSE(rig.eng->disc_in_view(car.position, track_reach_m(car, 0.1, 10.0)));
  }
  // The reach: 5 m/s for 0.5 s, 10 m/s2 over 0.5 s, half the 4.5 x 1.8 m diagonal.
  EXPECT_NEAR(track_reach_m(car, 0.5, 10.0), 2.5 + 1.25 + 0.5 * std::hypot(4.5, 1.8), 1e-12);
  Observation back = car;
  back.velocity_mps = -5;  // driving backwards reaches as far
  EXPECT_NEAR(track_reach_m(back, 0.5, 10.0), track_reach_m(car, 0.5, 10.0), 1e-12);
}

// n straight trajectories of `steps` steps from random places, headings and
// speeds around the crossing of crossing_xml.
TrajectoryBatch random_batch(int n, int steps, unsigned seed) {
  TrajectoryBatch batch;
  batch.resize(n, steps);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> px(-5, 15), py(-12, 4), ang(-M_PI, M_PI), spd(0, 10);
  for (int i = 0; i < n; ++i) {
    double x = px(rng), y = py(rng), h = ang(rng), v = spd(rng);
    for (int t = 0; t < steps; ++t) {
      const std::size_t k = static_cast<std::size_t>(i) * steps + t;
      batch.x[k] = x;
      batch.y[k] = y;
      batch.orientation_rad[k] = h;
      batch.velocity_mps[k] = v;
      x += 0.1 * v * std::cos(h);
      y += 0.1 * v * std::sin(h);
    }
  }
  return batch;
}

void expect_same_risk(const TrajectoryRisk& a, const TrajectoryRisk& b, int i) {
  EXPECT_EQ(a.max_risk, b.max_risk) << i;
  EXPECT_EQ(a.worst_agent, b.worst_agent) << i;
  EXPECT_EQ(a.worst_step, b.worst_step) << i;
  EXPECT_EQ(a.max_probability, b.max_probability) << i;
  EXPECT_EQ(a.max_harm, b.max_harm) << i;
  EXPECT_EQ(a.passes, b.passes) << i;
}

// RiskAssessor::assess_until_failure against assess on the same batch, for
// a strict and a lenient R_max, on one thread and two: the same pass or
// fail for every trajectory, the passing ones (and every complete one) bit
// for bit, the partial ones below the full rating; and
// SafetyModule::select_in_cost_order picks as assess() then select() do,
// rating its pick in full, the fallback too.
TEST(Assess, UntilFailureKeepsPassOrFailAndRatesThePassingInFull) {
  for (const double r_max : {1e-4, 0.02})
    for (const int threads : {1, 2}) {
      SafetyConfig s;
      s.r_max = r_max;
      EngineConfig cfg;
      cfg.threads = threads;
      Rig rig(crossing_xml(5, -6, 8, 2.5), cfg, s);
      rig.step(0, kEgo);
      const int N = 600;
      const TrajectoryBatch batch = random_batch(N, rig.safety->horizon_steps(), 3);
      std::vector<TrajectoryRisk> full(N), fast(N);
      const RiskAssessor ra(rig.safety->config(), threads);
      ra.assess(batch, rig.safety->predictions(), full);
      ra.assess_until_failure(batch, rig.safety->predictions(), fast, 0, N);
      int partial = 0, passing = 0, risky = 0;
      for (int i = 0; i < N; ++i) {
        const TrajectoryRisk &f = full[static_cast<std::size_t>(i)], &q = fast[static_cast<std::size_t>(i)];
        EXPECT_EQ(q.passes, f.passes) << i;
        passing += f.passes;
        risky += f.max_risk > r_max;
        if (q.complete) {
          expect_same_risk(q, f, i);
          continue;
        }
        ++partial;
        EXPECT_FALSE(q.passes) << i;
        EXPECT_LE(q.max_risk, f.max_risk) << i;
        EXPECT_LE(q.max_harm, f.max_harm) << i;
        EXPECT_LE(q.max_probability, f.max_probability) << i;
      }
      EXPECT_GT(passing, 0);
      EXPECT_GT(risky, 10);
      EXPECT_GT(partial, 0) << "no trajectory stopped at its first failing prediction";
      // Cost order: the batch as it is, then copies of one risky trajectory
      // (none passes: the fallback), each ending a little slower, so that
      // the fallback is the last, rated only in part before the pick.
      int x = -1;
      for (int i = 0; i < N && x < 0; ++i)
        if (full[static_cast<std::size_t>(i)].max_risk > r_max &&
            full[static_cast<std::size_t>(i)].worst_step < batch.steps - 1 &&
            batch.velocity_mps[static_cast<std::size_t>(i + 1) * batch.steps - 1] > 1)
          x = i;
      ASSERT_GE(x, 0);
      constexpr int kCopies = 5;
      TrajectoryBatch risky_only;
      risky_only.resize(kCopies, batch.steps);
      for (int k = 0; k < kCopies; ++k)
        for (int t = 0; t < batch.steps; ++t) {
          const std::size_t from = static_cast<std::size_t>(x) * batch.steps + t,
                            to = static_cast<std::size_t>(k) * batch.steps + t;
          risky_only.x[to] = batch.x[from];
          risky_only.y[to] = batch.y[from];
          risky_only.orientation_rad[to] = batch.orientation_rad[from];
          risky_only.velocity_mps[to] = batch.velocity_mps[from] - (t == batch.steps - 1 ? 0.1 * k : 0.0);
        }
      const TrajectoryBatch* batches[] = {&batch, &risky_only};
      for (const TrajectoryBatch* b : batches) {
        std::vector<TrajectoryRisk> all(static_cast<std::size_t>(b->count)), some(static_cast<std::size_t>(b->count));
        rig.safety->assess(*b, all);
        const Selection want = rig.safety->select(*b, all), got = rig.safety->select_in_cost_order(*b, some);
        ASSERT_GE(want.index, 0);
        EXPECT_EQ(got.index, want.index);
        EXPECT_EQ(got.fallback, want.fallback);
        EXPECT_EQ(got.fallback, b == &risky_only);
        if (b == &risky_only) EXPECT_EQ(got.index, kCopies - 1);
        EXPECT_TRUE(some[static_cast<std::size_t>(got.index)].complete);
        expect_same_risk(some[static_cast<std::size_t>(got.index)], all[static_cast<std::size_t>(want.index)],
                         got.index);
      }
    }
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
  const TrajectoryBatch batch = random_batch(N, T, 3);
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
  // A range alone (as the closed loop rates candidates in cost order) gives
  // the same bits for its trajectories, on one thread and on two, and
  // leaves the others untouched.
  for (Rig* rig : {&a, &b}) {
    std::vector<TrajectoryRisk> part(N);
    part[0].max_risk = part[N - 1].max_risk = -7;
    rig->safety->assess(batch, part, 1, 200);
    rig->safety->assess(batch, part, 201, N - 202);
    EXPECT_EQ(part[0].max_risk, -7);
    EXPECT_EQ(part[N - 1].max_risk, -7);
    for (int i = 1; i < N - 1; ++i) {
      EXPECT_EQ(part[static_cast<std::size_t>(i)].max_risk, ra[static_cast<std::size_t>(i)].max_risk);
      EXPECT_EQ(part[static_cast<std::size_t>(i)].max_harm, ra[static_cast<std::size_t>(i)].max_harm);
      EXPECT_EQ(part[static_cast<std::size_t>(i)].worst_agent, ra[static_cast<std::size_t>(i)].worst_agent);
    }
  }
  std::vector<TrajectoryRisk> part(N);
  EXPECT_THROW(a.safety->assess(batch, part, N - 1, 2), std::out_of_range);
  EXPECT_THROW(a.safety->assess(batch, part, -1, 2), std::out_of_range);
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
  // 600 trajectories x the phantoms' predictions: above the 2,000 pairs where
  // assess() goes parallel (TBB), so that path is counted too.
  std::vector<Vec2> many;
  for (int i = 0; i < 600; ++i) many.emplace_back(-10 + 0.04 * i, 0.001 * i);
  TrajectoryBatch wide = standing(many, T);
  std::vector<TrajectoryRisk> rw(many.size());
  for (int t = 0; t < 5; ++t) {
    rig.step(t, EgoState{Vec2(-10 + 0.1 * t, 0), 0, 8});
    rig.safety->assess(b, r);
    rig.safety->assess(wide, rw);
  }
  const long before = g_allocations.load();  // operator new, malloc, calloc, realloc
  for (int t = 5; t < 40; ++t) {
    rig.step(t, EgoState{Vec2(-10 + 0.1 * t, 0), 0, 8});
    rig.safety->assess(b, r);
    rig.safety->assess(wide, rw);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_GT(rig.safety->phantom_count(), 0);
  EXPECT_GE(static_cast<long>(many.size()) * rig.safety->predictions().count, 2000);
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

// A straight lanelet from (x0, y0) to (x1, y1) of the given width, as CommonRoad XML.
std::string lanelet_xml(int id, Vec2 a, Vec2 b, double width, const std::string& type = "urban") {
  const Vec2 t = (b - a).normalized(), n(-t.y(), t.x());
  const Vec2 l0 = a + 0.5 * width * n, l1 = b + 0.5 * width * n, r0 = a - 0.5 * width * n, r1 = b - 0.5 * width * n;
  return "<lanelet id=\"" + std::to_string(id) + "\"><leftBound>" + pt(l0.x(), l0.y()) + pt(l1.x(), l1.y()) +
         "</leftBound><rightBound>" + pt(r0.x(), r0.y()) + pt(r1.x(), r1.y()) + "</rightBound><laneletType>" + type +
         "</laneletType></lanelet>\n";
}

std::string box_xml(int id, const std::string& type, Vec2 c, double heading, double length, double width) {
  return "<staticObstacle id=\"" + std::to_string(id) + "\"><type>" + type + "</type><shape><rectangle><length>" +
         std::to_string(length) + "</length><width>" + std::to_string(width) +
         "</width></rectangle></shape><initialState><position>" + pt(c.x(), c.y()) + "</position><orientation><exact>" +
         std::to_string(heading) +
         "</exact></orientation><time><exact>0</exact></time></initialState></staticObstacle>\n";
}

std::string scenario_xml(const std::string& body) {
  return "<?xml version=\"1.0\"?>\n<commonRoad timeStepSize=\"0.1\" commonRoadVersion=\"2020a\">\n" + body +
         "</commonRoad>\n";
}

SafetyConfig vehicles_only() {
  SafetyConfig s;
  s.max_pedestrians = 0;
  return s;
}

// The reference counts the ego's own lanes: a car hidden behind a truck parked
// in the ego's lane appears there (paper profile); phantoms_on_route off, none.
TEST(Phantoms, CarBehindATruckParkedInTheEgoLane) {
  const std::string xml =
      scenario_xml(lanelet_xml(1, Vec2(-40, 0), Vec2(80, 0), 3.5) + box_xml(100, "truck", Vec2(12, 0), 0.0, 8, 2.5));
  Rig rig(xml, EngineConfig{}, vehicles_only());
  rig.step(0, kEgo);
  const auto ph = rig.phantoms_on(0);
  ASSERT_FALSE(ph.empty());
  bool car = false;
  for (const Agent& a : ph) {
    car = car || a.type == AgentType::Car;
    EXPECT_GT(a.position.x(), 16.0);  // behind the truck's rear at x = 16, in its shadow
    EXPECT_LT(a.position.x(), 42.0);  // inside the search area, s_ego + 52 m
    EXPECT_FALSE(rig.eng->point_visible(a.position));
    EXPECT_NEAR(a.orientation_rad, 0.0, 1e-6);  // the ego lane's direction
    EXPECT_EQ(a.time_to_path_s, 0.0);           // already on the path
    EXPECT_GT(a.predictions, 0);
  }
  EXPECT_TRUE(car);
  SafetyConfig off = vehicles_only();
  off.phantoms_on_route = false;
  Rig without(xml, EngineConfig{}, off);
  without.step(0, kEgo);
  EXPECT_TRUE(without.phantoms_on(0).empty());
}

// A crossing lanelet of width w, entirely out of the sensor's 5 m range: the
// class's fit rectangle (5.5 x 2.5 m car, 2 x 1 m bicycle) is wider than the
// lane, so its overlap with the occluded cells is exactly 5.5 w (2 w).
std::vector<Agent> crossing_phantoms(double w, const std::string& fit) {
  EngineConfig cfg;
  cfg.sensor_range_m = 5.0;
  SafetyConfig s = vehicles_only();
  s.phantoms_on_route = false;
  s.vehicle_fit = fit;
  Rig rig(scenario_xml(lanelet_xml(1, Vec2(-40, 0), Vec2(40, 0), 3.5) + lanelet_xml(2, Vec2(10, -40), Vec2(10, 40), w)),
          cfg, s);
  rig.step(0, kEgo);
  return rig.phantoms_on(1);
}

bool has(const std::vector<Agent>& v, AgentType t) {
  return std::any_of(v.begin(), v.end(), [&](const Agent& a) { return a.type == t; });
}

TEST(Phantoms, PartialFitJustAboveAndJustBelowTheThresholds) {
  // The grid rounds the rectangle up to whole rows (here 23 rows of 0.249 m
  // for the car's 5.5 m, 9 rows for the bicycle's 2 m), so "just below" lies
  // beyond that margin: it over-covers, never under-covers.
  // Car: 9 m2 of 5.5 x 2.5 m. 5.5 * 1.70 = 9.35 m2 fits; 5.5 * 1.50 = 8.25 m2
  // (8.6 m2 on the rounded rectangle) does not.
  EXPECT_TRUE(has(crossing_phantoms(1.70, "partial"), AgentType::Car));
  EXPECT_FALSE(has(crossing_phantoms(1.50, "partial"), AgentType::Car));
  // Bicycle: 1.7 m2 of 2 x 1 m. 2 * 0.90 = 1.8 m2 fits; 2 * 0.70 = 1.4 m2 (1.57 m2 rounded) does not.
  EXPECT_TRUE(has(crossing_phantoms(0.90, "partial"), AgentType::Bicycle));
  EXPECT_FALSE(has(crossing_phantoms(0.70, "partial"), AgentType::Bicycle));
  // strict's whole fit: the 2.5 m rectangle never fits a 1.7 m lane; a 3 m lane holds it.
  EXPECT_FALSE(has(crossing_phantoms(1.70, "whole"), AgentType::Car));
  EXPECT_TRUE(has(crossing_phantoms(3.0, "whole"), AgentType::Car));
  // Placed before the crossing (y = 0) or on it, driving toward it, nearest the ego first.
  for (const Agent& a : crossing_phantoms(3.0, "partial")) {
    EXPECT_LE(a.position.y(), 1e-6);
    EXPECT_GT(a.position.y(), -8.0);
    EXPECT_NEAR(a.orientation_rad, M_PI / 2, 1e-6);
  }
}

// The reference hides pedestrians behind static obstacles that are not
// buildings; strict counts buildings too.
TEST(Phantoms, BuildingsHidePedestriansOnlyInTheStrictProfile) {
  SafetyConfig paper;
  paper.max_vehicles = 0;
  SafetyConfig strict = profile_config("strict").safety;
  strict.max_vehicles = 0;
  const std::string building = crossing_xml(5, -6, 8, 2.5, "building");
  Rig a(building, EngineConfig{}, paper), b(building, EngineConfig{}, strict),
      c(crossing_xml(5, -6, 8, 2.5), EngineConfig{}, paper);
  a.step(0, kEgo);
  b.step(0, kEgo);
  c.step(0, kEgo);
  EXPECT_EQ(a.safety->phantom_count(), 0);
  EXPECT_GE(b.safety->phantom_count(), 1);
  EXPECT_GE(c.safety->phantom_count(), 1);  // a truck is a hiding place in both
}

// Behind a turn: an L-shaped route (east, then north at x = 0) with a
// building on the inner corner and a sidewalk behind it; a pedestrian
// appears on the sidewalk's hidden part only with pedestrians_behind_turns.
TEST(Phantoms, PedestrianBehindTheTurnOfThePath) {
  const std::string xml = scenario_xml(
      "<lanelet id=\"1\"><leftBound>" + pt(-60, 1.75) + pt(-1.75, 1.75) + "</leftBound><rightBound>" + pt(-60, -1.75) +
      pt(1.75, -1.75) + "</rightBound><successor ref=\"2\"/><laneletType>urban</laneletType></lanelet>\n" +
      "<lanelet id=\"2\"><leftBound>" + pt(-1.75, 1.75) + pt(-1.75, 60) + "</leftBound><rightBound>" + pt(1.75, -1.75) +
      pt(1.75, 60) + "</rightBound><predecessor ref=\"1\"/><laneletType>urban</laneletType></lanelet>\n" +
      lanelet_xml(3, Vec2(-30, 4.5), Vec2(-4.5, 4.5), 2.0, "sidewalk") +
      lanelet_xml(4, Vec2(-4.5, 4.5), Vec2(-4.5, 30), 2.0, "sidewalk") +
      box_xml(100, "building", Vec2(-14, 14), 0.0, 16, 16));
  SafetyConfig on;
  on.max_vehicles = 0;
  SafetyConfig off = on;
  off.pedestrians_behind_turns = false;
  const EgoState ego{Vec2(-20, 0), 0.0, 6.0};
  Rig a(xml, EngineConfig{}, on, {0, 1}), b(xml, EngineConfig{}, off, {0, 1});
  a.step(0, ego);
  b.step(0, ego);
  EXPECT_EQ(b.safety->phantom_count(), 0);
  ASSERT_EQ(a.safety->phantom_count(), 1);
  const Agent& p = a.safety->agents()[0];
  EXPECT_EQ(p.type, AgentType::Pedestrian);
  EXPECT_FALSE(a.eng->point_visible(p.position));
  EXPECT_LT(p.position.x(), -1.75);  // on the inner (left, then west) side of the turn
  EXPECT_GT(p.position.y(), 1.75);
  EXPECT_LE(std::hypot(p.position.x(), p.position.y()), 15.0 + 1.0);
}

// The harm check looks at each prediction at its own most probable step: a
// likely, harmless contact does not hide a less likely, harmful one.
TEST(Assess, HarmCheckedPerPrediction) {
  SafetyConfig cfg;
  cfg.r_max = 1.0;  // isolate the harm check
  RiskAssessor ra(cfg, 1);
  const int T = 5;
  TrajectoryBatch ego = standing({Vec2(0, 0)}, T);
  Predictions p;
  p.count = 2;
  p.steps = T;
  for (auto* v : {&p.x, &p.y, &p.cos_h, &p.sin_h, &p.v, &p.var_xx, &p.var_xy, &p.var_yy}) v->assign(2 * T, 0.0);
  for (int t = 0; t < 2 * T; ++t) {
    p.cos_h[static_cast<std::size_t>(t)] = 1.0;
    p.var_xx[static_cast<std::size_t>(t)] = p.var_yy[static_cast<std::size_t>(t)] = 0.01;
  }
  // 0: a car rolling at 1 m/s on the ego's centre (probability about 1, harm about 1 %);
  // 1: a pedestrian at 10 m/s on the box's front edge (probability about 0.5, harm about 38 %).
  const double half = 0.5 * (cfg.ego_length_m + cfg.margin_length_m);
  for (int t = 0; t < T; ++t) {
    p.v[static_cast<std::size_t>(t)] = 1.0;
    p.x[static_cast<std::size_t>(T + t)] = half;
    p.v[static_cast<std::size_t>(T + t)] = 10.0;
  }
  p.mass_kg = {1500.0, 75.0};
  p.is_protected = {1, 0};
  p.isotropic = {1, 1};
  p.agent = {0, 1};
  std::vector<TrajectoryRisk> r(1);
  ra.assess(ego, p, r);
  const double ped_harm = 1.0 / (1.0 + std::exp(3.164 - 0.288 * 10.0 * 1093 / (1093 + 75.0)));
  EXPECT_GT(r[0].max_probability, 0.9);
  EXPECT_NEAR(r[0].max_harm, ped_harm, 1e-6);
  EXPECT_GT(r[0].max_harm, cfg.harm_max);
  EXPECT_FALSE(r[0].passes);
  // Without the pedestrian the harmless contact passes.
  p.count = 1;
  ra.assess(ego, p, r);
  EXPECT_LT(r[0].max_harm, 0.05);
  EXPECT_TRUE(r[0].passes);
}

// The correlated branch of the probability against an independent
// computation: anisotropic, rotated covariances; the Gaussian's mass in the
// ego box by a brute-force midpoint sum in the world frame (the box's cells
// mapped out, the density evaluated there), not the kernel's ego-frame
// quadrature. Harm from the formulas (kernels::collision_harm, checked on its own
// in test_risk.cpp).
TEST(Assess, CorrelatedCovariancesAgainstBruteForceIntegration) {
  SafetyConfig cfg;
  cfg.max_distance_m = 1e9;  // no cut-off: the sum covers every step
  RiskAssessor ra(cfg, 1);
  const int T = 3;
  const double eh = 0.3, ev = 6.0;
  TrajectoryBatch ego;
  ego.resize(1, T);
  for (int t = 0; t < T; ++t) {
    ego.x[static_cast<std::size_t>(t)] = 0.6 * t * std::cos(eh);
    ego.y[static_cast<std::size_t>(t)] = 0.6 * t * std::sin(eh);
    ego.orientation_rad[static_cast<std::size_t>(t)] = eh;
    ego.velocity_mps[static_cast<std::size_t>(t)] = ev;
  }
  const double a = 0.5 * (cfg.ego_length_m + cfg.margin_length_m), b = 0.5 * (cfg.ego_width_m + cfg.margin_width_m);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> pos(-3, 3), sd(0.15, 1.5), ang(-M_PI, M_PI), spd(0, 12);
  double worst = 0;
  for (int j = 0; j < 40; ++j) {
    Predictions p;
    p.count = 1;
    p.steps = T;
    for (auto* v : {&p.x, &p.y, &p.cos_h, &p.sin_h, &p.v, &p.var_xx, &p.var_xy, &p.var_yy}) v->assign(T, 0.0);
    const double th = ang(rng), s1 = sd(rng), s2 = sd(rng), h = ang(rng), v = spd(rng);
    const double c = std::cos(th), sn = std::sin(th);
    const double xx = c * c * s1 * s1 + sn * sn * s2 * s2, yy = sn * sn * s1 * s1 + c * c * s2 * s2,
                 xy = c * sn * (s1 * s1 - s2 * s2);
    const double mx = pos(rng), my = pos(rng);
    for (int t = 0; t < T; ++t) {
      const auto k = static_cast<std::size_t>(t);
      p.x[k] = mx + 0.3 * t;
      p.y[k] = my;
      p.cos_h[k] = std::cos(h);
      p.sin_h[k] = std::sin(h);
      p.v[k] = v;
      p.var_xx[k] = xx;
      p.var_xy[k] = xy;
      p.var_yy[k] = yy;
    }
    p.mass_kg = {j % 2 ? 75.0 : 1500.0};
    p.is_protected = {static_cast<std::uint8_t>(j % 2 ? 0 : 1)};
    p.isotropic = {0};
    p.agent = {0};
    std::vector<TrajectoryRisk> r(1);
    ra.assess(ego, p, r);
    // Brute force: 400 x 200 midpoint cells of the box, in the world frame.
    const double det = xx * yy - xy * xy, norm = 1.0 / (2 * M_PI * std::sqrt(det));
    double expected = 0, expected_p = 0;
    for (int t = 0; t < T; ++t) {
      const auto k = static_cast<std::size_t>(t);
      const double ex = ego.x[k], ey = ego.y[k];
      constexpr int NU = 400, NW = 200;
      const double du = 2 * a / NU, dw = 2 * b / NW;
      double prob = 0;
      for (int iu = 0; iu < NU; ++iu)
        for (int iw = 0; iw < NW; ++iw) {
          const double u = -a + (iu + 0.5) * du, w = -b + (iw + 0.5) * dw;
          const double dx = ex + u * std::cos(eh) - w * std::sin(eh) - p.x[k];
          const double dy = ey + u * std::sin(eh) + w * std::cos(eh) - p.y[k];
          const double q = (yy * dx * dx - 2 * xy * dx * dy + xx * dy * dy) / det;
          prob += norm * std::exp(-0.5 * q) * du * dw;
        }
      const double harm =
          kernels::collision_harm(ev, std::cos(eh), std::sin(eh), v, std::cos(h), std::sin(h), p.x[k] - ex, p.y[k] - ey,
                                  p.mass_kg[0], p.is_protected[0] != 0, kernels::RiskParams{});
      expected = std::max(expected, prob * harm);
      expected_p = std::max(expected_p, prob);
    }
    EXPECT_NEAR(r[0].max_probability, expected_p, 2e-4) << j;
    EXPECT_NEAR(r[0].max_risk, expected, 2e-4) << j;
    worst = std::max(worst, std::fabs(r[0].max_probability - expected_p));
  }
  std::printf("correlated assess vs brute force: worst probability error %.2e\n", worst);
}

}  // namespace
}  // namespace umbra
