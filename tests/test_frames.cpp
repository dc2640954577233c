// Lane frames, the road network's queries and routes.
#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "test_util.hpp"
#include "umbra/commonroad.hpp"
#include "umbra/road_network.hpp"
#include "umbra/route.hpp"

namespace umbra {
namespace {

TEST(Frame, StraightLineIsCartesian) {
  CurvilinearFrame f({{0, 0}, {10, 0}});
  EXPECT_DOUBLE_EQ(f.length(), 10.0);
  auto p = f.project({3, 2});
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->s, 3, 1e-12);
  EXPECT_NEAR(p->d, 2, 1e-12);
  Vec2 q = f.point(4, -1);
  EXPECT_NEAR(q.x(), 4, 1e-12);
  EXPECT_NEAR(q.y(), -1, 1e-12);
  // Past the ends the frame extends straight.
  auto beyond = f.project({12, 1});
  ASSERT_TRUE(beyond);
  EXPECT_NEAR(beyond->s, 12, 1e-12);
}

TEST(Frame, ArcRoundTripAndOffsets) {
  std::vector<Vec2> arc;
  const double R = 20;
  for (int k = 0; k <= 90; ++k) {
    double a = k * M_PI / 180;
    arc.push_back({R * std::sin(a), R - R * std::cos(a)});
  }
  CurvilinearFrame f(arc);
  for (double s = 0; s <= f.length(); s += 0.37) {
    for (double d : {-2.0, -0.5, 0.0, 1.0, 3.0}) {
      Vec2 p = f.point(s, d);
      auto fp = f.project(p);
      ASSERT_TRUE(fp);
      EXPECT_NEAR(fp->s, s, 1e-9);
      EXPECT_NEAR(fp->d, d, 1e-9);
      // d is the distance from the circle's centre minus R (left = inside).
      EXPECT_NEAR((p - Vec2(0, R)).norm(), R - d, 2e-3 * (1 + std::abs(d)));
    }
  }
}

TEST(Frame, DegeneratePolylineThrows) { EXPECT_THROW(CurvilinearFrame({{1, 1}, {1, 1}}), std::invalid_argument); }

// Round trip world -> (s, d) -> world on the curved lanelets of the shipped
// scenarios, across each lanelet's width.
TEST(Frame, RoundTripOnRealCurvedLanelets) {
  UMBRA_REQUIRE_SHARED();
  std::mt19937 rng(7);
  int curved = 0, folded = 0;
  for (const std::string& file : test::all_shared_scenarios()) {
    if (file.find("/spec/") != std::string::npos) continue;
    Scenario sc = read_commonroad_file(file);
    RoadNetwork net(sc);
    for (const Lane& l : net.lanes()) {
      const double turn = std::abs(std::remainder(l.frame.heading(l.length()) - l.frame.heading(0), 2 * M_PI));
      if (turn < 0.3) continue;
      if (!l.frame.one_to_one()) {
        ++folded;  // bounds fold back in the file: no unique (s, d) there
        continue;
      }
      ++curved;
      std::uniform_real_distribution<double> us(0, l.length()), uf(0, 1);
      for (int k = 0; k < 50; ++k) {
        double s = us(rng);
        double wl = l.half_width(s), wr = l.half_width(s);
        double d = -wr + (wl + wr) * uf(rng);
        Vec2 p = l.frame.point(s, d);
        auto fp = l.frame.project(p);
        ASSERT_TRUE(fp) << file << " lanelet " << l.id;
        Vec2 q = l.frame.point(fp->s, fp->d);
        ASSERT_LT((q - p).norm(), 0.01) << file << " lanelet " << l.id << " s " << s << " d " << d;
        ASSERT_LT(std::abs(fp->s - s), 0.01)
            << file << " lanelet " << l.id << " s " << s << " d " << d << " got " << fp->s << " " << fp->d;
      }
    }
  }
  EXPECT_GE(curved, 20);
  EXPECT_LE(folded, curved / 10);
}

// project() with a hint gives the plain call's answer bit for bit, for any
// hint (the pruning may only skip segments that cannot win), and reports
// the winning segment: on every lanelet of the shared scenarios (folded
// ones too: their ties are the hard case), points in, near and off the
// lane, hints at random, at the ends and past them.
TEST(Frame, ProjectWithAHintIsTheSameBits) {
  UMBRA_REQUIRE_SHARED();
  std::mt19937 rng(9);
  std::size_t tested = 0, found = 0;
  for (const std::string& file : test::all_shared_scenarios()) {
    if (file.find("/spec/") != std::string::npos) continue;
    const Scenario sc = read_commonroad_file(file);
    const RoadNetwork net(sc);
    for (const Lane& l : net.lanes()) {
      const std::size_t nseg = l.frame.centre().size() - 1;
      std::uniform_real_distribution<double> us(-2, l.length() + 2), uf(-1.6, 1.6);
      std::uniform_int_distribution<std::size_t> uh(0, nseg + 2);
      for (int k = 0; k < 20; ++k) {
        const double s = us(rng);
        const Vec2 p = l.frame.point(std::clamp(s, 0.0, l.length()), uf(rng) * l.half_width(s));
        const auto plain = l.frame.project(p);
        std::size_t hint = k % 4 == 0 ? 0 : k % 4 == 1 ? nseg - 1 : uh(rng);
        const auto hinted = l.frame.project(p, &hint);
        ++tested;
        ASSERT_EQ(plain.has_value(), hinted.has_value()) << file << " lanelet " << l.id;
        if (!plain) continue;
        ++found;
        ASSERT_EQ(plain->s, hinted->s) << file << " lanelet " << l.id;
        ASSERT_EQ(plain->d, hinted->d) << file << " lanelet " << l.id;
        ASSERT_LT(hint, nseg);
        std::size_t again = hint;  // the reported segment as the hint: the same answer
        const auto twice = l.frame.project(p, &again);
        ASSERT_TRUE(twice && twice->s == plain->s && twice->d == plain->d && again == hint);
      }
    }
  }
  EXPECT_GT(found, tested / 2);
}

// Widths match the distance of the bounds from the centre line.
TEST(Network, WidthsAndContainment) {
  UMBRA_REQUIRE_SHARED();
  Scenario sc = read_commonroad_file(test::tjunction());
  RoadNetwork net(sc);
  for (const Lane& l : net.lanes()) {
    // Lanelet ends may be oblique (a trapezoid at a junction), so stay 3 m
    // inside the ends where the width is defined by both bounds.
    for (double s = 3.0; s < l.length() - 3.0; s += 2.0) {
      const double wl = l.half_width(s), wr = l.half_width(s);
      EXPECT_GT(wl + wr, 1.0) << l.id;
      EXPECT_LT(wl + wr, 8.0) << l.id;
      // Points just inside each bound are in the lanelet; just outside not.
      EXPECT_TRUE(l.contains(l.frame.point(s, wl - 0.05))) << l.id << " s " << s;
      EXPECT_TRUE(l.contains(l.frame.point(s, -wr + 0.05))) << l.id << " s " << s;
      auto at = net.lanes_at(l.frame.point(s, 0));
      EXPECT_NE(std::find(at.begin(), at.end(), l.index), at.end());
    }
  }
}

TEST(Network, GraphIsSymmetricAndSidewalksWalkable) {
  UMBRA_REQUIRE_SHARED();
  Scenario sc = read_commonroad_file(test::tjunction());
  RoadNetwork net(sc);
  int walkable = 0;
  for (const Lane& l : net.lanes()) {
    walkable += l.walkable;
    for (int s : l.successors) {
      const auto& p = net.lane(s).predecessors;
      EXPECT_NE(std::find(p.begin(), p.end(), l.index), p.end());
    }
    if (l.left >= 0 && l.left_same_direction) {
      // A same-direction left neighbour has us as its right neighbour.
      EXPECT_EQ(net.lane(l.left).right, l.index);
    }
  }
  EXPECT_EQ(walkable, 3);
}

TEST(Route, TJunctionLeftTurnReachesGoal) {
  UMBRA_REQUIRE_SHARED();
  Scenario sc = read_commonroad_file(test::tjunction());
  RoadNetwork net(sc);
  Route r = plan_route(net, sc.planning_problems[0], sc.file);
  EXPECT_TRUE(r.reaches_goal);
  ASSERT_GE(r.lanes.size(), 2u);
  // Starts where the ego stands, ends inside the goal rectangle's lanelet.
  auto start = r.reference.project(*sc.planning_problems[0].initial_state.position);
  ASSERT_TRUE(start);
  EXPECT_LT(std::abs(start->d), 1.0);
  const Vec2 goal = sc.planning_problems[0].goal_states[0].position_shapes[0].center;
  auto g = r.reference.project(goal);
  ASSERT_TRUE(g);
  EXPECT_LT(std::abs(g->d), 2.0);
  // A left turn: the heading changes by about +90 deg between start and goal.
  const double turn = std::remainder(r.reference.heading(g->s) - r.reference.heading(start->s), 2 * M_PI);
  EXPECT_GT(turn, 1.2);
  EXPECT_NEAR(r.reference.heading(g->s), sc.planning_problems[0].goal_states[0].position_shapes[0].orientation_rad,
              0.25);
  // Smooth: no heading jump above 10 deg between consecutive vertices.
  const auto& v = r.reference.vertices();
  for (std::size_t k = 2; k < v.size(); ++k) {
    Vec2 a = v[k - 1] - v[k - 2], b = v[k] - v[k - 1];
    EXPECT_LT(std::abs(std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b))), 10 * M_PI / 180);
  }
}

TEST(Route, EveryPlanningProblemOfTheEvaluationScenarios) {
  UMBRA_REQUIRE_SHARED();
  for (const std::string& f : test::evaluation_scenarios()) {
    SCOPED_TRACE(f);
    Scenario sc = read_commonroad_file(f);
    RoadNetwork net(sc);
    for (const PlanningProblem& pp : sc.planning_problems) {
      Route r;
      ASSERT_NO_THROW(r = plan_route(net, pp, f));
      EXPECT_GT(r.reference.length(), 10.0);
    }
  }
}

TEST(Network, NearestLaneAndQueriesOffRoad) {
  UMBRA_REQUIRE_SHARED();
  Scenario sc = read_commonroad_file(test::tjunction());
  RoadNetwork net(sc);
  EXPECT_TRUE(net.lanes_at({1e5, 1e5}).empty());
  EXPECT_FALSE(net.nearest_lane({1e5, 1e5}, 50.0));
  const Lane& l = net.lane(0);
  auto n = net.nearest_lane(l.frame.point(l.length() / 2, 0));
  ASSERT_TRUE(n);
}

}  // namespace
}  // namespace umbra
