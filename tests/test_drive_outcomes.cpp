// How a drive ends on small hand-made roads: route fallbacks, CommonRoad's
// goal rules, collision classes, the recorded ego among the obstacles; and
// the planner's sampling and limits.
#include <cmath>
#include <memory>
#include <numbers>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "test_util.hpp"
#include "umbra/closed_loop.hpp"
#include "umbra/commonroad.hpp"
#include "umbra/engine.hpp"
#include "umbra/error.hpp"
#include "umbra/geometry.hpp"
#include "umbra/planner.hpp"
#include "umbra/route.hpp"

namespace umbra {
namespace {

// A straight lanelet along +x from x0 to x1, between y_right and y_left.
Lanelet straight(Id id, double x0, double x1, double y_right, double y_left, std::vector<Id> successors = {}) {
  Lanelet l;
  l.id = id;
  l.left_bound = {Vec2(x0, y_left), Vec2(0.5 * (x0 + x1), y_left), Vec2(x1, y_left)};
  l.right_bound = {Vec2(x0, y_right), Vec2(0.5 * (x0 + x1), y_right), Vec2(x1, y_right)};
  l.successors = std::move(successors);
  l.types = {LaneletType::Urban};
  return l;
}

PlanningProblem problem(Vec2 start, double heading, double v, State goal) {
  PlanningProblem pp;
  pp.id = 1;
  pp.initial_state.time_step = Interval{0, 0};
  pp.initial_state.position = start;
  pp.initial_state.orientation_rad = Interval{heading, heading};
  pp.initial_state.velocity_mps = Interval{v, v};
  pp.goal_states = {std::move(goal)};
  return pp;
}

State goal_on(Id lanelet) {
  State g;
  g.position_lanelets = {lanelet};
  return g;
}

bool has_lane(const RoadNetwork& net, const Route& r, Id id) {
  for (int l : r.lanes)
    if (net.lane(l).id == id) return true;
  return false;
}

TEST(Route, ChangesLaneWhenOnlyTheNeighbourLeadsToTheGoal) {
  Lanelet a = straight(1, 0, 60, -2, 2, {3}), b = straight(2, 0, 60, 2, 6, {4});
  a.adjacent_left = LaneletRef{2, true};
  b.adjacent_right = LaneletRef{1, true};
  const RoadNetwork net = road_network_from_lanelets({a, b, straight(3, 60, 120, -2, 2), straight(4, 60, 120, 2, 6)});
  const Route r = plan_route(net, problem(Vec2(5, 0), 0, 5, goal_on(4)));
  EXPECT_TRUE(r.reaches_goal);
  EXPECT_TRUE(r.warning.empty());
  EXPECT_TRUE(has_lane(net, r, 2) && has_lane(net, r, 4));
  EXPECT_FALSE(has_lane(net, r, 3));
}

TEST(Route, TriesEveryLaneletUnderTheStart) {
  // Two overlapping lanelets hold the start, both along +x; only the second leads on.
  const RoadNetwork net = road_network_from_lanelets(
      {straight(1, 0, 50, -2, 2), straight(2, 0, 50, -1.5, 2.5, {3}), straight(3, 50, 100, -1.5, 2.5)});
  const Route r = plan_route(net, problem(Vec2(10, 0.2), 0, 5, goal_on(3)));
  EXPECT_TRUE(r.reaches_goal);
  EXPECT_TRUE(has_lane(net, r, 2) && has_lane(net, r, 3));
}

TEST(Route, NoRouteToTheGoalWarnsAndDrivesTheStraightestChain) {
  // The goal lanelet lies behind the start: nothing leads there.
  const RoadNetwork net = road_network_from_lanelets(
      {straight(1, 0, 50, -2, 2, {2}), straight(2, 50, 100, -2, 2), straight(9, -60, -10, -2, 2)});
  const Route r = plan_route(net, problem(Vec2(5, 0), 0, 5, goal_on(9)), "map.xml");
  EXPECT_FALSE(r.reaches_goal);
  EXPECT_NE(r.warning.find("map.xml:"), std::string::npos) << r.warning;
  EXPECT_NE(r.warning.find("straightest chain"), std::string::npos);
  EXPECT_TRUE(has_lane(net, r, 1) && has_lane(net, r, 2));
  EXPECT_GT(r.reference.length(), 90.0);
}

TEST(Route, GoalGivenByAShapeOnlyTouchingALanelet) {
  const RoadNetwork net = road_network_from_lanelets({straight(1, 0, 50, -2, 2, {2}), straight(2, 50, 100, -2, 2)});
  State g;
  ShapePrimitive rect;
  rect.kind = ShapePrimitive::Kind::Rectangle;
  rect.center = Vec2(80, 3.5);  // its centre beside the road, a corner on lanelet 2
  rect.length_m = 4;
  rect.width_m = 4;
  g.position_shapes = {rect};
  const Route r = plan_route(net, problem(Vec2(5, 0), 0, 5, g));
  EXPECT_TRUE(r.reaches_goal);
  EXPECT_TRUE(has_lane(net, r, 2));
}

TEST(Route, StartOnNoLaneletIsAnInputError) {
  const RoadNetwork net = road_network_from_lanelets({straight(1, 0, 50, -2, 2)});
  EXPECT_THROW(plan_route(net, problem(Vec2(5, 40), 0, 5, goal_on(1))), InputError);
}

TEST(Goal, EveryGivenFieldMustHoldAtTheSameStep) {
  const RoadNetwork net = road_network_from_lanelets({straight(1, 0, 50, -2, 2)});
  State g = goal_on(1);
  g.time_step = Interval{10, 20};
  g.velocity_mps = Interval{2, 6};
  g.orientation_rad = Interval{-0.2, 0.2};
  const Vec2 in(25, 0);
  EXPECT_TRUE(goal_state_reached(g, net, in, 0.1, 4, 15));
  EXPECT_FALSE(goal_state_reached(g, net, Vec2(25, 5), 0.1, 4, 15));  // off the lanelet
  EXPECT_FALSE(goal_state_reached(g, net, in, 0.1, 4, 9));            // too early
  EXPECT_FALSE(goal_state_reached(g, net, in, 0.1, 4, 21));           // too late
  EXPECT_FALSE(goal_state_reached(g, net, in, 0.1, 7, 15));           // too fast
  EXPECT_FALSE(goal_state_reached(g, net, in, 0.5, 4, 15));           // wrong heading
  // An orientation interval across +-pi holds for angles on either side.
  State w;
  w.orientation_rad = Interval{3.0, 3.4};
  EXPECT_TRUE(goal_state_reached(w, net, in, -3.1, 0, 0));
  EXPECT_FALSE(goal_state_reached(w, net, in, 0.0, 0, 0));
  // A goal without a position holds anywhere; a circle and a point radius.
  State c;
  ShapePrimitive circle;
  circle.kind = ShapePrimitive::Kind::Circle;
  circle.center = Vec2(40, 0);
  circle.radius_m = 3;
  c.position_shapes = {circle};
  EXPECT_TRUE(goal_state_reached(c, net, Vec2(42, 0), 0, 0, 0));
  EXPECT_FALSE(goal_state_reached(c, net, Vec2(44, 0), 0, 0, 0));
}

// A road of 200 m, the ego standing at x = 40 with a goal far ahead and a
// desired speed of almost nothing (so it stays put).
Scenario standing_ego_scenario() {
  Scenario sc;
  sc.file = "hand-made";
  sc.dt_s = 0.1;
  sc.lanelets = {straight(1, 0, 200, -2, 2)};
  State goal = goal_on(1);
  goal.time_step = Interval{100, 100};  // only at step 100
  sc.planning_problems = {problem(Vec2(40, 0), 0, 0, goal)};
  return sc;
}

// A car on the lane at x0 moving along +x at v (m/s) for `steps` steps.
Obstacle moving_car(Id id, double x0, double v, int steps) {
  Obstacle o;
  o.id = id;
  o.role = ObstacleRole::Dynamic;
  o.type = ObstacleType::Car;
  ShapePrimitive rect;
  rect.length_m = 4.5;
  rect.width_m = 1.8;
  o.shape = {rect};
  for (int k = 0; k <= steps; ++k) {
    State s;
    s.time_step = Interval{static_cast<double>(k), static_cast<double>(k)};
    s.position = Vec2(x0 + v * k * 0.1, 0);
    s.orientation_rad = Interval{0, 0};
    s.velocity_mps = Interval{v, v};
    if (k == 0) o.initial_state = s;
    else o.trajectory.push_back(s);
  }
  return o;
}

TEST(DriveOutcome, ReplayedCarIntoTheStandingEgoIsStruck) {
  Scenario sc = standing_ego_scenario();
  sc.obstacles = {moving_car(7, 10, 10, 120)};  // from 30 m behind at 10 m/s
  DriveOptions o;
  o.mode = DriveMode::Baseline;
  o.planner.desired_speed_mps = 1e-3;
  // Without the cost of driving into a prediction: the ego stays put (with
  // it, it drives away from the car closing in from behind).
  o.planner.w_predicted_collision = 0;
  const DriveResult r = drive(sc, o);
  ASSERT_TRUE(r.collision);
  EXPECT_EQ(r.outcome, DriveOutcome::Struck);
  EXPECT_EQ(r.collision_obstacle, 7);
  EXPECT_FALSE(r.goal_reached);
  EXPECT_GT(r.collision_step, 10);                   // it needs about 2.5 s to close the gap
  EXPECT_EQ(r.steps.back().step, r.collision_step);  // the run stops there
}

TEST(DriveOutcome, TimeGoalMissedIsATimeoutAndATimeGoalMetIsGoal) {
  Scenario sc = standing_ego_scenario();
  DriveOptions o;
  o.mode = DriveMode::Baseline;
  o.planner.desired_speed_mps = 1e-3;
  const DriveResult r = drive(sc, o);
  EXPECT_EQ(r.outcome, DriveOutcome::Goal);  // still on lanelet 1 at step 100
  EXPECT_NEAR(r.time_to_goal_s, 10.0, 1e-9);
  o.steps = 50;
  EXPECT_EQ(drive(sc, o).outcome, DriveOutcome::Timeout);
}

// A goal region 80-100 m down a straight road that opens only at step 150:
// at its nominal speed the ego would pass it near step 80 and miss it.
Scenario late_goal_scenario() {
  Scenario sc;
  sc.file = "hand-made";
  sc.dt_s = 0.1;
  sc.lanelets = {straight(1, 0, 400, -2, 2)};
  State goal;
  ShapePrimitive box;
  box.length_m = 20;
  box.width_m = 4;
  box.center = Vec2(90, 0);
  goal.position_shapes = {box};
  goal.time_step = Interval{150, 200};
  sc.planning_problems = {problem(Vec2(10, 0), 0, 10, goal)};
  return sc;
}

TEST(DriveOutcome, EarlyEgoHoldsInTheGoalRegionUntilItsTimeOpens) {
  const Scenario sc = late_goal_scenario();
  const RoadNetwork net(sc);
  const Route route = plan_route(net, sc.planning_problems[0]);
  const GoalApproach g = goal_approach(sc.planning_problems[0], net, route.reference);
  ASSERT_TRUE(g.valid);
  const double s_start = route.reference.project(Vec2(10, 0))->s;
  EXPECT_NEAR(g.s_in_m - s_start, 70.0, 0.6);  // the region along the path, to the scan's 0.5 m
  EXPECT_NEAR(g.s_out_m - s_start, 90.0, 0.6);
  EXPECT_EQ(g.first_step, 150);
  EXPECT_EQ(g.last_step, 200);
  // Before the window: a stop mid-region, the floor toward its first step;
  // inside the window (not yet in the region): the floor toward its last
  // step; after it: none.
  // The floor enters the region as it opens: at 10 m/s, 71 m in 15 s need
  // no more than the average; standing, twice the average at the end.
  const double entry = g.s_in_m + kGoalEntryMarginM - s_start;
  const PlannerStop early = goal_stop(g, s_start, 10.0, 0, sc.dt_s);
  EXPECT_TRUE(early.active);
  EXPECT_NEAR(early.s_stop_m, 0.5 * (g.s_in_m + g.s_out_m), 1e-9);
  EXPECT_NEAR(early.floor_mps, entry / 15.0, 1e-9);
  EXPECT_NEAR(goal_stop(g, s_start, 0.0, 0, sc.dt_s).floor_mps, 2 * entry / 15.0, 1e-9);
  // Late (1 s left for the whole approach): well above any desired speed.
  EXPECT_NEAR(goal_stop(g, s_start, 10.0, 140, sc.dt_s).floor_mps, 2 * entry - 10.0, 1e-9);
  const PlannerStop open = goal_stop(g, s_start, 10.0, 150, sc.dt_s);  // 5 s left
  EXPECT_TRUE(open.active);
  EXPECT_NEAR(open.floor_mps, std::max(entry / 5.0, 2 * entry / 5.0 - 10.0), 1e-9);
  EXPECT_NEAR(goal_stop(g, s_start, 10.0, 199, sc.dt_s).floor_mps, 2 * entry / 0.1 - 10.0, 1e-6);
  EXPECT_FALSE(goal_stop(g, s_start, 10.0, 200, sc.dt_s).active);
  EXPECT_FALSE(goal_stop(g, g.s_out_m + 1, 10.0, 10, sc.dt_s).active);

  DriveOptions o;
  o.mode = DriveMode::Baseline;
  const DriveResult r = drive(sc, o);
  EXPECT_EQ(r.outcome, DriveOutcome::Goal);
  EXPECT_NEAR(r.time_to_goal_s, 15.0, 1e-9);  // at the window's first step
  EXPECT_GT(r.steps.back().x, 80.0);
  EXPECT_LT(r.steps.back().x, 100.0);
  // Without the hold it drives past: the same drive with the region's time
  // ignored by the planner would leave it (a drive at constant speed 10 m/s
  // passes x = 100 at step 90).
  double fastest = 0;
  for (const DriveStep& st : r.steps) fastest = std::max(fastest, st.velocity_mps);
  EXPECT_GT(fastest, 10.0 - 1e-9);  // it did not crawl from the start
}

// A late ego with a goal velocity interval: the floor stays inside the
// interval's upper part (arriving too fast misses the goal too), and the
// stop carries the interval, the entry and the deadline for the goal term.
TEST(DriveOutcome, LateFloorStaysInsideTheGoalsVelocityInterval) {
  Scenario sc = late_goal_scenario();
  sc.planning_problems[0].goal_states[0].velocity_mps = Interval{5.0, 9.0};
  const RoadNetwork net(sc);
  const Route route = plan_route(net, sc.planning_problems[0]);
  const GoalApproach g = goal_approach(sc.planning_problems[0], net, route.reference);
  ASSERT_TRUE(g.valid);
  const double s_start = route.reference.project(Vec2(10, 0))->s;
  const PlannerStop late = goal_stop(g, s_start, 10.0, 140, sc.dt_s);  // would need about 130 m/s
  EXPECT_NEAR(late.floor_mps, 9.0 - kGoalSpeedHeadroom * 4.0, 1e-12);
  EXPECT_EQ(late.entry_lo_mps, 5.0);
  EXPECT_EQ(late.entry_hi_mps, 9.0);
  EXPECT_NEAR(late.entry_m, g.s_in_m + kGoalEntryMarginM, 1e-12);
  EXPECT_NEAR(late.exit_m, g.s_out_m, 1e-12);
  // The delay counts from the window's middle (step 175), then its end.
  EXPECT_NEAR(late.deadline_s, 3.5, 1e-9);
  EXPECT_NEAR(goal_stop(g, s_start, 10.0, 180, sc.dt_s).deadline_s, 2.0, 1e-9);
  // Standing early: the floor is the interval's lower bound.
  EXPECT_NEAR(goal_stop(g, g.s_in_m + 5, 0.0, 0, sc.dt_s).floor_mps, 5.0, 1e-12);
}

TEST(DriveOutcome, RecordedEgoAmongTheObstaclesIsLeftOut) {
  Scenario sc = standing_ego_scenario();
  sc.obstacles = {moving_car(5, 60, 0, 150), moving_car(3, 40.2, 0, 150)};
  sc.obstacles[0].role = ObstacleRole::Dynamic;
  ASSERT_EQ(find_ego_obstacle(sc, sc.planning_problems[0]), std::optional<std::size_t>(1));
  // Not when it stands a metre off, or turned across.
  Scenario off = sc;
  off.obstacles[1] = moving_car(3, 41.5, 0, 150);
  EXPECT_FALSE(find_ego_obstacle(off, off.planning_problems[0]));
  // Never a building, a static obstacle or a pedestrian on that spot.
  for (const auto& [role, type] : {std::pair{ObstacleRole::Environment, ObstacleType::Building},
                                   std::pair{ObstacleRole::Static, ObstacleType::Car},
                                   std::pair{ObstacleRole::Dynamic, ObstacleType::Pedestrian}}) {
    Scenario other = sc;
    other.obstacles[1].role = role;
    other.obstacles[1].type = type;
    EXPECT_FALSE(find_ego_obstacle(other, other.planning_problems[0]));
  }
  DriveOptions o;
  o.mode = DriveMode::Baseline;
  o.planner.desired_speed_mps = 1e-3;
  const DriveResult r = drive(sc, o);
  EXPECT_EQ(r.ego_obstacle, 3);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings[0].find("obstacle 3"), std::string::npos);
  EXPECT_FALSE(r.collision);
}

// The first feasible candidate (the one a baseline drives) at step k.
double first_s_at(const FrenetPlanner& p, int k) { return p.frenet(0, k).s; }

// The goal term: with a deadline the cheapest candidate enters the region
// about in time, where without it (weight 0) the cheapest keeps the desired speed
// and is late; a GoalTest met by some candidates makes the cheapest one of
// them, and a candidate that leaves the region without meeting it is not.
TEST(Planner, GoalTermPrefersCandidatesThatEnterInTimeAndMeetTheGoal) {
  const RoadNetwork net = road_network_from_lanelets({straight(1, 0, 300, -4, 4)});
  const Route route = plan_route(net, problem(Vec2(10, 0), 0, 5, goal_on(1)));
  FrenetState st;
  st.s = route.reference.project(Vec2(10, 0))->s;
  st.s_d = 5;
  PlannerStop stop;
  stop.active = true;
  stop.s_stop_m = st.s + 40;
  stop.floor_mps = 5;
  stop.entry_m = st.s + 15;  // 15 m in 2 s: an average of 7.5 m/s from 5 m/s
  stop.exit_m = st.s + 30;
  stop.deadline_s = 2.0;
  const int k_deadline = 20;
  const auto plan_with = [&](double w, GoalTest test) {
    PlannerConfig cfg;
    cfg.desired_speed_mps = 5;
    cfg.w_goal_late = w;
    auto p = std::make_unique<FrenetPlanner>(net, route.reference, route.lanes, cfg, 0.1);
    p->set_stop(stop);
    if (test) p->set_goal_test(std::move(test));
    p->plan(st, {});
    return p;
  };
  const auto off = plan_with(0.0, nullptr);
  ASSERT_GT(off->feasible().count, 0);
  EXPECT_LT(first_s_at(*off, k_deadline), stop.entry_m - 2.0);  // late by more than 2 m
  const auto on = plan_with(300.0, nullptr);
  ASSERT_GT(on->feasible().count, 0);
  // In time but for about a step (the term trades 0.1 s, 3, against jerk).
  EXPECT_GT(first_s_at(*on, k_deadline), stop.entry_m - 1.0);
  EXPECT_GT(first_s_at(*on, k_deadline), first_s_at(*off, k_deadline) + 3.0);

  // A region on the left half only (y 0.5 .. 1.5, the offsets of 1 m): the
  // cheapest candidate must pass through it, not beside it.
  const auto meets = [](int, const Vec2& p, double, double) {
    return p.x() > 25 && p.x() < 40 && p.y() > 0.5 && p.y() < 1.5;
  };
  const auto left = plan_with(300.0, meets);
  ASSERT_GT(left->feasible().count, 0);
  const TrajectoryBatch& b = left->feasible();
  bool met = false;
  for (int k = 0; k < b.steps; ++k)
    met = met || meets(k, Vec2(b.x[static_cast<std::size_t>(k)], b.y[static_cast<std::size_t>(k)]), 0, 0);
  EXPECT_TRUE(met);
  // Without the test the cheapest stays near the centre line: the check
  // above could fail.
  bool met_off = false;
  const TrajectoryBatch& bo = on->feasible();
  for (int k = 0; k < bo.steps; ++k)
    met_off = met_off || meets(k, Vec2(bo.x[static_cast<std::size_t>(k)], bo.y[static_cast<std::size_t>(k)]), 0, 0);
  EXPECT_FALSE(met_off);
}

TEST(Planner, SamplesEightHundredCandidatesWithinTheLimits) {
  const RoadNetwork net = road_network_from_lanelets({straight(1, 0, 300, -2, 2), straight(2, 0, 300, 2, 6)});
  PlanningProblem pp = problem(Vec2(10, 0), 0, 8, goal_on(1));
  const Route route = plan_route(net, pp);
  PlannerConfig cfg;
  FrenetPlanner planner(net, route.reference, route.lanes, cfg, 0.1);
  EXPECT_EQ(planner.candidates(), 800);
  FrenetState st;
  st.s = 10;
  st.s_d = 8;
  planner.plan(st, {});
  const TrajectoryBatch& b = planner.feasible();
  EXPECT_EQ(b.count + planner.rejected().count, 800);
  ASSERT_GT(b.count, 50);
  EXPECT_GT(planner.rejected().count, 50);  // the far offsets leave the road, the short end times are too harsh
  const double kappa = cfg.max_curvature_1pm();
  EXPECT_NEAR(kappa, std::tan(1.066) / 2.578, 1e-12);
  for (int i = 0; i < b.count; ++i)
    for (int t = 1; t < b.steps; ++t) {
      const FrenetState& f = planner.frenet(i, t);
      EXPECT_LE(std::fabs(f.s_dd), cfg.max_accel_mps2 + 1e-6);
      const std::size_t k = static_cast<std::size_t>(i) * b.steps + t;
      const double step = std::hypot(b.x[k] - b.x[k - 1], b.y[k] - b.y[k - 1]);
      const double turn = std::fabs(wrap_angle(b.orientation_rad[k] - b.orientation_rad[k - 1]));
      if (step > 0.05) {
        EXPECT_LE(turn / step, kappa + 1e-9);
      }
      // Lateral acceleration: speed x yaw rate, the yaw rate averaged over
      // 0.3 s (the planner's window, which keeps the reference path's vertex
      // noise out of the limit).
      if (t >= 3) {
        const std::size_t j = k - 3;
        const double v = 0.5 * (b.velocity_mps[k] + b.velocity_mps[j]);
        const double yaw = std::fabs(wrap_angle(b.orientation_rad[k] - b.orientation_rad[j])) / 0.3;
        EXPECT_LE(yaw * v, cfg.max_accel_mps2 + 1e-9);
      }
      // On the road: inside one of the two lanelets.
      EXPECT_LE(std::fabs(b.y[k] - 2.0), 4.0 + 1e-9);
    }
  // The top end speed is v + a_max / 2 (no fixed cap).
  double top = 0;
  for (int i = 0; i < b.count; ++i)
    top = std::max(top, b.velocity_mps[static_cast<std::size_t>(i) * b.steps + b.steps - 1]);
  EXPECT_GT(top, 8.0 + 0.5 * cfg.max_accel_mps2 - 1.0);
}

}  // namespace
}  // namespace umbra
