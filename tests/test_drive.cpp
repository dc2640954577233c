// The closed loop on the paper's hidden-cyclist case (kept short), and the
// planner's candidates.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "alloc_count.hpp"
#include "test_util.hpp"
#include "umbra/closed_loop.hpp"
#include "umbra/commonroad.hpp"
#include "umbra/geometry.hpp"
#include "umbra/planner.hpp"
#include "umbra/road_network.hpp"
#include "umbra/route.hpp"

namespace umbra {
namespace {

// follow_lanes: how both modes predict the visible cyclist (lanes, or the
// constant-velocity straight line of the paper's comparison).
DriveResult drive_cyclist(DriveMode mode, bool follow_lanes = false) {
  DriveOptions o;
  o.mode = mode;
  o.prediction.follow_lanes = follow_lanes;
  o.steps = 45;  // the cyclist appears at step 15 and crosses the ego's path by step 35
  o.agents = {AddedAgent{ObstacleType::Bicycle, Vec2(16.2, 9.5), 5.5, 15, std::nullopt}};
  return drive(read_commonroad_file(test::tjunction()), o);
}

double min_acceleration(const DriveResult& r) {
  double a = 0;
  for (const auto& s : r.steps) a = std::min(a, s.acceleration_mps2);
  return a;
}

// With straight-line predictions, as in the paper's comparison: the baseline
// sees the cyclist late and only as crossing straight on.
TEST(Drive, HiddenCyclistOursSlowsEarlyAndDoesNotCollideBaselineDoesWorse) {
  UMBRA_REQUIRE_SHARED();
  const DriveResult ours = drive_cyclist(DriveMode::Ours);
  const DriveResult base = drive_cyclist(DriveMode::Baseline);
  EXPECT_FALSE(ours.collision);
  // The baseline collides, or at least has to brake harder.
  EXPECT_TRUE(base.collision || min_acceleration(base) < min_acceleration(ours) - 0.5)
      << "baseline min acceleration " << min_acceleration(base) << ", ours " << min_acceleration(ours);
  // Before the cyclist is visible, ours is already slower than the baseline.
  ASSERT_GE(ours.agent_visible_step[0], 0);
  const int vis = ours.agent_visible_step[0];
  double v_ours = 0, v_base = 0;
  for (const auto& s : ours.steps)
    if (s.step == vis) v_ours = s.velocity_mps;
  for (const auto& s : base.steps)
    if (s.step == vis) v_base = s.velocity_mps;
  EXPECT_LT(v_ours, v_base - 0.5);
  // Every driven trajectory of ours passed R_max unless it was the fallback.
  for (const auto& s : ours.steps) {
    if (!s.fallback) {
      EXPECT_LE(s.max_risk, 0.10 + 1e-12);
    }
  }
}

// ZAM_Urban-3_34 (docs/reproduction.md): its pedestrians exist at steps 0
// and 1 only; pedestrian 444, last seen stepping onto the ego's lane 36 m
// ahead, is tracked out of sight and holds the ego below the speed its goal
// needs. Without tracked obstacles in the risk (max_tracked 0), with
// drop_tracks_in_view, or without that one pedestrian, the ego reaches the goal.
TEST(Drive, APedestrianTrackedOutOfSightHoldsTheEgoBackOnUrban3_34) {
  UMBRA_REQUIRE_SHARED();
  const Scenario sc = read_commonroad_file(test::shared_scenarios() + "/extra/ZAM_Urban-3_34_P-48837.xml");
  const DriveOptions o;
  const DriveResult held = drive(sc, o);
  EXPECT_FALSE(held.collision);
  EXPECT_FALSE(held.goal_reached);
  DriveOptions untracked = o;
  untracked.cfg.safety.max_tracked = 0;
  EXPECT_TRUE(drive(sc, untracked).goal_reached);
  // drop_tracks_in_view: every place it could have reached is in view at once.
  DriveOptions dropping = o;
  dropping.cfg.safety.drop_tracks_in_view = true;
  EXPECT_TRUE(drive(sc, dropping).goal_reached);
  Scenario without = sc;
  const auto it =
      std::find_if(without.obstacles.begin(), without.obstacles.end(), [](const Obstacle& ob) { return ob.id == 444; });
  ASSERT_NE(it, without.obstacles.end());
  without.obstacles.erase(it);
  const DriveResult free = drive(without, o);
  EXPECT_TRUE(free.goal_reached);
  EXPECT_FALSE(free.collision);
}

// With lane-following predictions (the default) the baseline, once it sees
// the cyclist, foresees its path along the lanelet and avoids it as well;
// ours still slows before the cyclist is visible and never collides.
TEST(Drive, HiddenCyclistWithLanePredictionsOursSlowsBeforeItIsVisible) {
  UMBRA_REQUIRE_SHARED();
  const DriveResult ours = drive_cyclist(DriveMode::Ours, true);
  const DriveResult base = drive_cyclist(DriveMode::Baseline, true);
  EXPECT_FALSE(ours.collision);
  EXPECT_FALSE(base.collision);
  ASSERT_GE(ours.agent_visible_step[0], 0);
  const int vis = ours.agent_visible_step[0];
  double v_ours = -1, v_base = -1;
  for (const auto& s : ours.steps)
    if (s.step == vis) v_ours = s.velocity_mps;
  for (const auto& s : base.steps)
    if (s.step == vis) v_base = s.velocity_mps;
  ASSERT_GE(v_ours, 0);
  ASSERT_GE(v_base, 0);
  EXPECT_LT(v_ours, v_base - 0.5);
}

// The planning cycle (engine step, safety update, forecasts, planner,
// assessment, selection, following) allocates nothing once warmed up: what
// a fixed-latency loop needs (docs/reliability.md, "Soak").
TEST(Drive, PlanningCyclesAllocateNothingAfterWarmUp) {
  UMBRA_REQUIRE_SHARED();
  constexpr int kWarmUpCycles = 10, kCycles = 80;
  DriveOptions o;
  o.steps = kCycles;
  o.cfg.threads = 1;
  o.agents = {AddedAgent{ObstacleType::Bicycle, Vec2(16.2, 9.5), 5.5, 15, std::nullopt}};
  std::vector<long> per_cycle;
  per_cycle.reserve(kCycles);
  long last = -1;
  const DriveResult r = drive(read_commonroad_file(test::tjunction()), o, [&](const DriveView&) {
    const long now = g_allocations.load();
    if (last >= 0) per_cycle.push_back(now - last);
    last = now;
  });
  ASSERT_GT(static_cast<int>(per_cycle.size()), kWarmUpCycles + 20) << "the drive ended early";
  for (std::size_t k = kWarmUpCycles; k < per_cycle.size(); ++k) EXPECT_EQ(per_cycle[k], 0) << "cycle " << k + 1;
  EXPECT_FALSE(r.collision);
}

TEST(Drive, AddedAgentFollowsItsLanelet) {
  const Scenario sc = read_commonroad_file(test::default_scenario());
  const RoadNetwork net(sc);
  const Lane& l = net.lane(0);
  const Vec2 p = l.frame.point(0.3 * l.length());
  const Scenario out = with_added_agents(sc, net, {AddedAgent{ObstacleType::Car, p, 5.0, 3, std::nullopt}});
  ASSERT_EQ(out.obstacles.size(), sc.obstacles.size() + 1);
  const Obstacle& o = out.obstacles.back();
  EXPECT_EQ(o.first_step(), 3);
  EXPECT_FALSE(o.pose_at(2).has_value());
  const auto a = o.pose_at(3), b = o.pose_at(13);
  ASSERT_TRUE(a && b);
  EXPECT_NEAR((b->position - a->position).norm(), 5.0, 0.05);  // 1 s at 5 m/s along a straight lanelet
  EXPECT_NEAR(a->orientation_rad, l.frame.heading(0.3 * l.length()), 1e-6);
  EXPECT_THROW(with_added_agents(sc, net, {AddedAgent{ObstacleType::Car, Vec2(1e6, 1e6), 5.0, 0, std::nullopt}}),
               std::invalid_argument);
}

// The bundled scenario's route and a planner on it (default config), the
// ego at the planning problem's start at 7 m/s.
struct BundledPlanner {
  const Scenario sc = read_commonroad_file(test::default_scenario());
  const RoadNetwork net{sc};
  const Route route = plan_route(net, sc.planning_problems.at(0));
  const PlannerConfig cfg;
  FrenetPlanner planner{net, route.reference, route.lanes, cfg, sc.dt_s};
  const FrenetState st = start();
  FrenetState start() const {
    const auto f = route.reference.project(*sc.planning_problems.at(0).initial_state.position);
    FrenetState x;
    x.s = f.value().s;
    x.d = f.value().d;
    x.s_d = 7.0;
    return x;
  }
};

TEST(Planner, CandidatesAreSortedFeasibleAndWithinLimits) {
  BundledPlanner bp;
  const Route& route = bp.route;
  const PlannerConfig& cfg = bp.cfg;
  FrenetPlanner& planner = bp.planner;
  const FrenetState& st = bp.st;
  planner.plan(st, {});
  const TrajectoryBatch& b = planner.feasible();
  ASSERT_GT(b.count, 10);
  for (int i = 1; i < b.count; ++i) EXPECT_LE(planner.cost(i - 1), planner.cost(i));
  for (int i = 0; i < b.count; ++i)
    for (int t = 1; t < b.steps; ++t) {
      const FrenetState& x = planner.frenet(i, t);
      EXPECT_LE(x.s_dd, cfg.max_accel_mps2 + 1e-6);
      EXPECT_GE(x.s_dd, -cfg.max_accel_mps2 - 1e-6);
      EXPECT_GE(x.s_d, -0.1);
    }
  // The cheapest free candidate heads for the desired speed.
  EXPECT_GT(b.velocity_mps[static_cast<std::size_t>(b.steps - 1)], 8.0);
  // An obstacle standing on the path ahead removes every candidate that reaches it.
  ObstacleForecast wall;
  const Vec2 ahead = route.reference.point(st.s + 12.0);
  wall.centre.assign(static_cast<std::size_t>(planner.steps()), ahead);
  wall.heading_rad.assign(static_cast<std::size_t>(planner.steps()), route.reference.heading(st.s + 12.0));
  wall.length_m = 4;
  wall.width_m = 8;
  planner.plan(st, std::vector<ObstacleForecast>{wall});
  const TrajectoryBatch& c = planner.feasible();
  for (int i = 0; i < c.count; ++i) {
    const std::size_t last = static_cast<std::size_t>(i) * c.steps + c.steps - 1;
    EXPECT_LT(route.reference.project(Vec2(c.x[last], c.y[last]))->s, st.s + 12.0);
  }
  EXPECT_GT(planner.rejected().count, 0);
}

// The hard check against brute force: 60 standing obstacles (pedestrian
// boxes, random headings) on and beside the path; a candidate is feasible
// with them exactly when it was feasible without them and its grown box
// meets none of theirs at any step (boxes_overlap at every step, no
// shortcut).
TEST(Planner, HardCheckRejectsExactlyTheCandidatesThatMeetAnObstacle) {
  BundledPlanner bp;
  const Route& route = bp.route;
  const PlannerConfig& cfg = bp.cfg;
  FrenetPlanner& planner = bp.planner;
  const FrenetState& st = bp.st;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ahead(4, 60), side(-6, 6), turn(-M_PI, M_PI);
  std::vector<ObstacleForecast> peds(60);
  for (ObstacleForecast& o : peds) {
    const double s = st.s + ahead(rng);
    const Vec2 p = route.reference.point(s) +
                   side(rng) * Vec2(-std::sin(route.reference.heading(s)), std::cos(route.reference.heading(s)));
    o.centre.assign(static_cast<std::size_t>(planner.steps()), p);
    o.heading_rad.assign(static_cast<std::size_t>(planner.steps()), turn(rng));
    o.length_m = o.width_m = 0.6;
    o.speed_mps = 0;
  }
  const double len = cfg.ego_length_m + 2 * cfg.obstacle_margin_m, wid = cfg.ego_width_m + 2 * cfg.obstacle_margin_m;
  auto meets_one = [&](const TrajectoryBatch& b, int i) {
    for (const ObstacleForecast& o : peds)
      for (int t = 0; t < b.steps; ++t) {
        const std::size_t k = static_cast<std::size_t>(i) * b.steps + t;
        if (boxes_overlap(Vec2(b.x[k], b.y[k]), b.orientation_rad[k], len, wid, o.centre[static_cast<std::size_t>(t)],
                          o.heading_rad[static_cast<std::size_t>(t)], o.length_m, o.width_m))
          return true;
      }
    return false;
  };
  planner.plan(st, {});
  int free = 0, blocked = 0;
  for (int i = 0; i < planner.feasible().count; ++i) (meets_one(planner.feasible(), i) ? blocked : free) += 1;
  ASSERT_GT(blocked, 20) << "the obstacles must block some candidates";
  ASSERT_GT(free, 20);
  planner.plan(st, peds);
  EXPECT_EQ(planner.feasible().count, free);
  for (int i = 0; i < planner.feasible().count; ++i) EXPECT_FALSE(meets_one(planner.feasible(), i)) << i;
  // A forecast that is not finite is not skipped however far it is: the
  // separating-axis test's answer for it (an overlap) stands.
  ObstacleForecast bad = peds[0];
  bad.centre.assign(bad.centre.size(), route.reference.point(st.s) + Vec2(500, 500));
  bad.heading_rad[3] = std::numeric_limits<double>::quiet_NaN();
  planner.plan(st, std::vector<ObstacleForecast>{bad});
  EXPECT_EQ(planner.feasible().count, 0);
}

// The road check against brute force (every lanelet's containment test), on
// points spread over each shared scenario's map and beyond: the corridor
// shortcut and the network's index answer as the whole network does.
TEST(Planner, RoadCheckIsTheBruteForceAnswer) {
  UMBRA_REQUIRE_SHARED();
  int checked = 0, on_road = 0;
  for (const std::string& file : test::all_shared_scenarios()) {
    const Scenario sc = read_commonroad_file(file);
    if (sc.planning_problems.empty() || sc.lanelets.empty()) continue;
    const RoadNetwork net(sc);
    Route route;
    try {
      route = plan_route(net, sc.planning_problems[0]);
    } catch (const std::exception&) {
      continue;  // a start on no lanelet
    }
    const FrenetPlanner planner(net, route.reference, route.lanes, PlannerConfig{}, sc.dt_s);
    Box2 all{net.lane(0).box.lo, net.lane(0).box.hi};
    for (const Lane& l : net.lanes()) {
      all.lo = all.lo.cwiseMin(l.box.lo);
      all.hi = all.hi.cwiseMax(l.box.hi);
    }
    const Vec2 pad(10, 10), lo = all.lo - pad, span = all.hi + pad - lo;
    std::uint64_t state = 12345;
    for (int i = 0; i < 4000; ++i) {
      // Half the points near the route (where the corridor decides), half anywhere.
      state = state * 6364136223846793005ULL + 1442695040888963407ULL;
      const double u = static_cast<double>(state >> 11) / 9007199254740992.0;
      state = state * 6364136223846793005ULL + 1442695040888963407ULL;
      const double w = static_cast<double>(state >> 11) / 9007199254740992.0;
      const double s = u * route.reference.length();
      const Vec2 p =
          i % 2 ? route.reference.point(s) + Vec2(8 * w - 4, 8 * u - 4) : lo + Vec2(u * span.x(), w * span.y());
      bool brute = false;
      for (const Lane& l : net.lanes()) brute = brute || (!l.walkable && l.contains(p));
      EXPECT_EQ(planner.drivable_at(p), brute) << file << " at " << p.transpose();
      ++checked;
      on_road += brute ? 1 : 0;
    }
  }
  EXPECT_GT(checked, 40000);
  EXPECT_GT(on_road, checked / 10);  // the points test both answers
}

// The paper's sweep (paper profile): every R_max from 0.05 to infinity drives
// the T-junction with the hidden cyclist to the goal without a collision,
// and the stricter thresholds are slower through the turn.
TEST(Drive, EveryRmaxCompletesTheTJunctionAndStricterIsSlowerAtTheTurn) {
  UMBRA_REQUIRE_SHARED();
  const Scenario sc = read_commonroad_file(test::tjunction());
  for (int cadence : {1, 3}) {  // every step, and the published code's every 3rd
    double last_turn_v = -1, turn_010 = -1;
    for (double r_max : {0.05, 0.10, 0.20, std::numeric_limits<double>::infinity()}) {
      DriveOptions o;
      o.agents = {AddedAgent{ObstacleType::Bicycle, Vec2(16.2, 9.5), 5.5, 15, std::nullopt}};
      o.cfg.safety.r_max = r_max;
      o.cfg.cadence_steps = cadence;
      const DriveResult r = drive(sc, o);
      EXPECT_FALSE(r.collision) << "R_max " << r_max << " cadence " << cadence << " at step " << r.collision_step;
      EXPECT_TRUE(r.goal_reached) << "R_max " << r_max << " cadence " << cadence;
      // Slowest speed through the left turn, 20 m to 40 m past the start.
      double turn_v = 1e9;
      for (const DriveStep& st : r.steps)
        if (st.s_m >= r.steps.front().s_m + 20 && st.s_m <= r.steps.front().s_m + 40)
          turn_v = std::min(turn_v, st.velocity_mps);
      // Stricter is slower: 0.05 <= 0.10 <= 0.20 at the turn. Infinity leaves
      // only the harm check, which governs 0.20 too: between those two the
      // closed loop may differ either way (0.2 m/s at cadence 3), so infinity
      // is held against 0.10.
      if (std::isinf(r_max)) EXPECT_GE(turn_v, turn_010 - 1e-9) << "cadence " << cadence;
      else EXPECT_GE(turn_v, last_turn_v - 1e-9) << "R_max " << r_max << " cadence " << cadence;
      if (r_max == 0.10) turn_010 = turn_v;
      last_turn_v = turn_v;
    }
  }
  EXPECT_FALSE(drive_cyclist(DriveMode::Ours).collision);
}

// fallback "feasible" (the reference): when nothing passes the risk check,
// the planner's lowest end speed among the kinematically feasible candidates
// is driven; "collision_free" takes it among the collision-free ones.
TEST(Drive, FallbackTakesTheConfiguredCandidateSet) {
  UMBRA_REQUIRE_SHARED();
  const Scenario sc = read_commonroad_file(test::tjunction());
  for (const char* which : {"feasible", "collision_free"}) {
    DriveOptions o;
    o.steps = 60;
    o.cfg.safety.r_max = 0.0;  // nothing with any risk passes
    o.cfg.safety.harm_max = 0.0;
    o.cfg.safety.fallback = which;
    int fallbacks = 0;
    drive(sc, o, [&](const DriveView& v) {
      if (!v.step.fallback || v.planner.feasible().count == 0) return;
      ++fallbacks;
      const TrajectoryBatch& fb = v.planner.fallback_batch();
      const bool is_planner_fallback =
          std::fabs(v.chosen.x.back() - fb.x.back()) < 1e-9 && std::fabs(v.chosen.y.back() - fb.y.back()) < 1e-9;
      if (std::string(which) == "feasible") {
        EXPECT_TRUE(is_planner_fallback) << "step " << v.step.step;
      } else {
        // Among the collision-free candidates, the lowest end speed.
        const TrajectoryBatch& f = v.planner.feasible();
        double lowest = 1e9;
        for (int i = 0; i < f.count; ++i)
          lowest = std::min(lowest, f.velocity_mps[static_cast<std::size_t>(i) * f.steps + f.steps - 1]);
        EXPECT_NEAR(v.chosen.velocity_mps.back(), lowest, 1e-9) << "step " << v.step.step;
      }
    });
    EXPECT_GT(fallbacks, 0) << which;
  }
}

// cadence_steps 3: the module runs and the planner replans every 3rd step
// only; in between the ego follows the last plan.
TEST(Drive, CadenceRunsTheModuleEveryKthStep) {
  UMBRA_REQUIRE_SHARED();
  DriveOptions o;
  o.steps = 30;
  o.cfg.cadence_steps = 3;
  const DriveResult r = drive(read_commonroad_file(test::tjunction()), o);
  ASSERT_EQ(r.steps.size(), 30u);
  for (std::size_t k = 0; k < r.steps.size(); ++k) {
    EXPECT_EQ(r.steps[k].module_ran, k % 3 == 0) << k;
    if (k % 3 != 0) {
      EXPECT_EQ(r.steps[k].phantoms, r.steps[k - 1].phantoms);
      EXPECT_EQ(r.steps[k].candidates, r.steps[k - 1].candidates);
    }
  }
  // The ego still moves every step.
  for (std::size_t k = 1; k < r.steps.size(); ++k) EXPECT_GT(r.steps[k].s_m, r.steps[k - 1].s_m);
}

// Obstacles out of sight enter the planner's predictions (ours): their last
// constant-velocity prediction, shifted in time, for track_timeout_s; never
// longer, and only the part of it still ahead.
TEST(Drive, VanishedObstaclesStayInThePlannersPredictionsFor2s) {
  UMBRA_REQUIRE_SHARED();
  DriveOptions o;
  o.agents = {AddedAgent{ObstacleType::Bicycle, Vec2(16.2, 9.5), 5.5, 15, std::nullopt}};
  const Scenario sc = with_added_agents(read_commonroad_file(test::tjunction()),
                                        RoadNetwork(read_commonroad_file(test::tjunction())), o.agents);
  o.agents.clear();  // already in sc
  std::vector<int> last_seen(sc.obstacles.size(), -1);
  int vanished = 0;
  drive(sc, o, [&](const DriveView& v) {
    const std::vector<char>& vis = v.eng.visible_obstacle();
    for (std::size_t k = 0; k < sc.obstacles.size(); ++k)
      if (k < vis.size() && vis[k]) last_seen[k] = v.step.step;
    for (const ObstacleForecast& f : v.forecasts) {
      ASSERT_GE(f.obstacle, 0);
      const auto k = static_cast<std::size_t>(f.obstacle);
      if (last_seen[k] == v.step.step) continue;  // visible now
      ++vanished;
      const int unseen = v.step.step - last_seen[k];
      ASSERT_GE(last_seen[k], 0);
      EXPECT_LE(unseen * sc.dt_s, o.cfg.safety.track_timeout_s + 1e-9);
      EXPECT_EQ(static_cast<int>(f.centre.size()), v.planner.steps() - unseen);
    }
    // Every dynamic obstacle seen within the timeout is in the predictions.
    for (std::size_t k = 0; k < sc.obstacles.size(); ++k) {
      const int unseen = v.step.step - last_seen[k];
      if (last_seen[k] < 0 || sc.obstacles[k].role != ObstacleRole::Dynamic ||
          unseen * sc.dt_s > o.cfg.safety.track_timeout_s + 1e-9 || unseen >= v.planner.steps())
        continue;
      bool found = false;
      for (const ObstacleForecast& f : v.forecasts) found = found || f.obstacle == static_cast<int>(k);
      EXPECT_TRUE(found) << "obstacle " << k << " at step " << v.step.step;
    }
  });
  EXPECT_GT(vanished, 0);  // the cyclist goes out of sight behind the ego after it crossed
}

// The closed loop is deterministic whatever the thread count: the same steps
// with 1 and 2 worker threads (everything but the measured times).
TEST(Drive, SameStepsWithOneAndTwoThreads) {
  UMBRA_REQUIRE_SHARED();
  const Scenario sc = read_commonroad_file(test::tjunction());
  DriveResult r[2];
  for (int k = 0; k < 2; ++k) {
    DriveOptions o;
    o.steps = 60;
    o.cfg.threads = k + 1;
    o.agents = {AddedAgent{ObstacleType::Bicycle, Vec2(16.2, 9.5), 5.5, 15, std::nullopt}};
    r[k] = drive(sc, o);
  }
  ASSERT_EQ(r[0].steps.size(), r[1].steps.size());
  for (std::size_t i = 0; i < r[0].steps.size(); ++i) {
    const DriveStep &a = r[0].steps[i], &b = r[1].steps[i];
    EXPECT_EQ(a.s_m, b.s_m) << i;
    EXPECT_EQ(a.x, b.x) << i;
    EXPECT_EQ(a.y, b.y) << i;
    EXPECT_EQ(a.orientation_rad, b.orientation_rad) << i;
    EXPECT_EQ(a.velocity_mps, b.velocity_mps) << i;
    EXPECT_EQ(a.max_risk, b.max_risk) << i;
    EXPECT_EQ(a.phantoms, b.phantoms) << i;
    EXPECT_EQ(a.tracked, b.tracked) << i;
    EXPECT_EQ(a.feasible, b.feasible) << i;
    EXPECT_EQ(a.fallback, b.fallback) << i;
    EXPECT_EQ(a.collision, b.collision) << i;
  }
}

}  // namespace
}  // namespace umbra
