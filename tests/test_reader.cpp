// The CommonRoad reader on the real shared scenarios.
#include <cmath>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <pugixml.hpp>

#include "test_util.hpp"
#include "umbra/commonroad.hpp"
#include "umbra/error.hpp"
#include "umbra/road_network.hpp"

namespace umbra {
namespace {

TEST(Reader, TJunctionContent) {
  UMBRA_REQUIRE_SHARED();
  Scenario sc = read_commonroad_file(test::tjunction());
  EXPECT_EQ(sc.version, "2020a");
  EXPECT_DOUBLE_EQ(sc.dt_s, 0.1);
  ASSERT_EQ(sc.lanelets.size(), 15u);
  int sidewalks = 0, urban = 0;
  for (const Lanelet& l : sc.lanelets) {
    sidewalks += l.has_type(LaneletType::Sidewalk);
    urban += l.has_type(LaneletType::Urban);
  }
  EXPECT_EQ(sidewalks, 3);
  EXPECT_EQ(urban, 12);
  const Obstacle* truck = sc.find_obstacle(19222);
  ASSERT_NE(truck, nullptr);
  EXPECT_EQ(truck->type, ObstacleType::Truck);
  EXPECT_EQ(truck->role, ObstacleRole::Static);
  ASSERT_EQ(truck->shape.size(), 1u);
  EXPECT_DOUBLE_EQ(truck->shape[0].length_m, 10.0);
  EXPECT_DOUBLE_EQ(truck->shape[0].width_m, 3.0);
  EXPECT_DOUBLE_EQ(truck->initial_state.position->x(), 14.0);
  EXPECT_DOUBLE_EQ(truck->initial_state.position->y(), 10.0);
  const Obstacle* building = sc.find_obstacle(1402);
  ASSERT_NE(building, nullptr);
  EXPECT_EQ(building->type, ObstacleType::Building);
  ASSERT_EQ(sc.planning_problems.size(), 1u);
  const PlanningProblem& pp = sc.planning_problems[0];
  EXPECT_NEAR(pp.initial_state.velocity_mps->lo, 7.0, 1e-12);
  ASSERT_EQ(pp.goal_states.size(), 1u);
  EXPECT_DOUBLE_EQ(pp.goal_states[0].time_step->lo, 146);
  EXPECT_DOUBLE_EQ(pp.goal_states[0].time_step->hi, 200);
  ASSERT_EQ(pp.goal_states[0].position_shapes.size(), 1u);
  EXPECT_DOUBLE_EQ(pp.goal_states[0].position_shapes[0].center.y(), 50.0);
  // Speed limits come from the traffic signs (274 with a value in m/s).
  int limited = 0;
  for (const Lanelet& l : sc.lanelets) limited += l.speed_limit_mps.has_value();
  EXPECT_EQ(limited, 12);
  EXPECT_EQ(sc.intersections.size(), 1u);
  EXPECT_TRUE(sc.warnings.empty());
}

// Counts of what each file holds, taken by a plain DOM walk independent of the
// reader, must match what the reader returns.
TEST(Reader, EverySharedFileLoadsWithMatchingCounts) {
  UMBRA_REQUIRE_SHARED();
  auto files = test::all_shared_scenarios();
  ASSERT_GE(files.size(), 30u);
  for (const std::string& f : files) {
    if (f.find("/spec/") != std::string::npos) continue;
    SCOPED_TRACE(f);
    Scenario sc;
    ASSERT_NO_THROW(sc = read_commonroad_file(f));
    pugi::xml_document doc;
    ASSERT_TRUE(doc.load_file(f.c_str()));
    pugi::xml_node root = doc.child("commonRoad");
    std::size_t lanelets = 0, obstacles = 0, problems = 0, signs = 0, lights = 0, dynamic = 0;
    for (pugi::xml_node n : root.children()) {
      std::string t = n.name();
      lanelets += t == "lanelet";
      obstacles += t == "staticObstacle" || t == "dynamicObstacle" || t == "environmentObstacle" || t == "obstacle";
      dynamic += t == "dynamicObstacle" || (t == "obstacle" && std::string(n.child_value("role")) == "dynamic");
      problems += t == "planningProblem";
      signs += t == "trafficSign";
      lights += t == "trafficLight";
    }
    EXPECT_EQ(sc.lanelets.size(), lanelets);
    EXPECT_EQ(sc.obstacles.size(), obstacles);
    EXPECT_EQ(sc.planning_problems.size(), problems);
    EXPECT_EQ(sc.traffic_signs.size(), signs);
    EXPECT_EQ(sc.traffic_lights.size(), lights);
    std::size_t dyn = 0;
    for (const Obstacle& o : sc.obstacles) dyn += o.role == ObstacleRole::Dynamic;
    EXPECT_EQ(dyn, dynamic);
    // And the road network builds on every file.
    ASSERT_NO_THROW(RoadNetwork net(sc));
  }
}

TEST(Reader, Format2018bObstaclesAndSpeedLimits) {
  UMBRA_REQUIRE_SHARED();
  Scenario sc = read_commonroad_file(test::shared_scenarios() + "/extra/2018b/DEU_Ffb-1_7_T-1.xml");
  EXPECT_EQ(sc.version, "2018b");
  const Obstacle* car = sc.find_obstacle(200);
  ASSERT_NE(car, nullptr);
  EXPECT_EQ(car->role, ObstacleRole::Dynamic);
  EXPECT_EQ(car->type, ObstacleType::Car);
  EXPECT_FALSE(car->trajectory.empty());
  auto pose = car->pose_at(0);
  ASSERT_TRUE(pose);
  EXPECT_NEAR(pose->position.x(), 25.8871, 1e-9);
}

TEST(Reader, OccupancySetsCirclesAndGroups) {
  UMBRA_REQUIRE_SHARED();
  Scenario sc = read_commonroad_file(test::shared_scenarios() + "/extra/test_reading_all.xml");
  int with_occupancy = 0;
  for (const Obstacle& o : sc.obstacles) {
    if (o.occupancy_set.empty()) continue;
    ++with_occupancy;
    Shape s = o.footprint_at(1);
    ASSERT_FALSE(s.empty());
    EXPECT_EQ(s[0].kind, ShapePrimitive::Kind::Circle);
    EXPECT_DOUBLE_EQ(s[0].radius_m, 2.0);
  }
  EXPECT_GE(with_occupancy, 1);
  const Obstacle* circle = sc.find_obstacle(3);
  ASSERT_NE(circle, nullptr);
  EXPECT_EQ(circle->shape[0].kind, ShapePrimitive::Kind::Circle);
}

TEST(Reader, RepeatedTrajectoryTimeIsWarnedNotFatal) {
  UMBRA_REQUIRE_SHARED();
  Scenario sc = read_commonroad_file(test::shared_scenarios() + "/extra/ZAM_Urban-3_3_Repair.xml");
  bool warned = false;
  for (const auto& w : sc.warnings) warned |= w.find("repeats time step") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(Reader, DynamicObstaclePoseInterpolatesAndEnds) {
  UMBRA_REQUIRE_SHARED();
  Scenario sc = read_commonroad_file(test::evaluation_scenarios().back());
  const Obstacle* dyn = nullptr;
  for (const Obstacle& o : sc.obstacles)
    if (o.role == ObstacleRole::Dynamic && o.trajectory.size() > 5) dyn = &o;
  ASSERT_NE(dyn, nullptr);
  const State& st = dyn->trajectory[3];
  auto pose = dyn->pose_at(static_cast<int>(st.time_step->lo));
  ASSERT_TRUE(pose);
  EXPECT_DOUBLE_EQ(pose->position.x(), st.position->x());
  EXPECT_FALSE(dyn->pose_at(dyn->last_step() + 1));
  EXPECT_TRUE(dyn->footprint_at(dyn->last_step() + 1).empty());
}

// Skipped trajectory time steps: read, interpolated linearly, and warned once
// per obstacle with the line of the state after its first gap and the count (the shared
// pedestrian-crowd file holds 34 such obstacles).
TEST(Reader, SkippedTimeStepsAreInterpolatedAndWarnedWithTheirLine) {
  auto st = [](int t, double x) {
    return "<state><position><point><x>" + std::to_string(x) +
           "</x><y>0</y></point></position><orientation><exact>0</exact></orientation><time><exact>" +
           std::to_string(t) + "</exact></time><velocity><exact>10</exact></velocity></state>\n";
  };
  const std::string xml =
      "<?xml version=\"1.0\"?>\n<commonRoad timeStepSize=\"0.1\" commonRoadVersion=\"2020a\">\n"
      "<dynamicObstacle id=\"7\"><type>car</type><shape><rectangle><length>4</length><width>2</width></rectangle>"
      "</shape><initialState><position><point><x>0</x><y>0</y></point></position><orientation><exact>0</exact>"
      "</orientation><time><exact>0</exact></time><velocity><exact>10</exact></velocity></initialState>\n"
      "<trajectory>\n" +
      st(1, 1) + st(4, 4) + st(5, 5) + st(9, 9) + "</trajectory></dynamicObstacle>\n</commonRoad>\n";
  const Scenario sc = read_commonroad_string(xml, "gaps.xml");
  std::vector<std::string> gaps;
  for (const auto& w : sc.warnings)
    if (w.find("skips time steps") != std::string::npos) gaps.push_back(w);
  ASSERT_EQ(gaps.size(), 1u);
  EXPECT_NE(gaps[0].find("gaps.xml:6: obstacle 7 skips time steps 2-3 (5 missing in all)"), std::string::npos)
      << gaps[0];
  const auto p = sc.obstacles.at(0).pose_at(7);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->position.x(), 7.0, 1e-9);
  UMBRA_REQUIRE_SHARED();
  const Scenario crowd = read_commonroad_file(test::shared_scenarios() + "/extra/ZAM_Urban-3_34_P-48837.xml");
  int n = 0;
  for (const auto& w : crowd.warnings) n += w.find("skips time steps") != std::string::npos;
  EXPECT_EQ(n, 34);
}

// A gap an obstacle could not cross at its kind's plausible speed (the
// pedestrian-crowd files' 100 m jumps between steps 1 and 20): absent inside
// it, present at both ends, warned with the speed; a plausible gap of the
// same obstacle is still interpolated.
TEST(Reader, ImplausibleGapMakesTheObstacleAbsentInsideIt) {
  auto st = [](int t, double x) {
    return "<state><position><point><x>" + std::to_string(x) +
           "</x><y>0</y></point></position><orientation><exact>0</exact></orientation><time><exact>" +
           std::to_string(t) + "</exact></time><velocity><exact>1</exact></velocity></state>\n";
  };
  // Steps 1 -> 20: 95 m in 1.9 s (50 m/s, a pedestrian cannot); 22 -> 25: 0.3 m in 0.3 s.
  const std::string xml =
      "<?xml version=\"1.0\"?>\n<commonRoad timeStepSize=\"0.1\" commonRoadVersion=\"2020a\">\n"
      "<dynamicObstacle id=\"9\"><type>pedestrian</type><shape><circle><radius>0.3</radius></circle>"
      "</shape><initialState><position><point><x>0</x><y>0</y></point></position><orientation><exact>0</exact>"
      "</orientation><time><exact>0</exact></time><velocity><exact>1</exact></velocity></initialState>\n"
      "<trajectory>\n" +
      st(1, 0.1) + st(20, 95.1) + st(21, 95.2) + st(22, 95.3) + st(25, 95.6) +
      "</trajectory></dynamicObstacle>\n</commonRoad>\n";
  const Scenario sc = read_commonroad_string(xml, "jump.xml");
  const Obstacle& o = sc.obstacles.at(0);
  EXPECT_TRUE(o.pose_at(1));
  for (int t = 2; t < 20; ++t) EXPECT_FALSE(o.pose_at(t)) << "step " << t;
  EXPECT_TRUE(o.footprint_at(10).empty());
  ASSERT_TRUE(o.pose_at(20));
  EXPECT_NEAR(o.pose_at(20)->position.x(), 95.1, 1e-9);
  ASSERT_TRUE(o.pose_at(24));  // the plausible gap: interpolated
  EXPECT_NEAR(o.pose_at(24)->position.x(), 95.5, 1e-9);
  std::vector<std::string> absent;
  for (const auto& w : sc.warnings)
    if (w.find("would move at") != std::string::npos) absent.push_back(w);
  ASSERT_EQ(absent.size(), 1u);
  EXPECT_NE(absent[0].find("jump.xml:6: obstacle 9 would move at 50 m/s across skipped time steps 2-19, more than a "
                           "pedestrian can (7 m/s); it is absent inside 1 such gap"),
            std::string::npos)
      << absent[0];
  UMBRA_REQUIRE_SHARED();
  const Scenario crowd = read_commonroad_file(test::shared_scenarios() + "/extra/ZAM_Urban-3_34_P-48837.xml");
  int n = 0;
  for (const auto& w : crowd.warnings) n += w.find("would move at") != std::string::npos;
  EXPECT_EQ(n, 34);  // every gap of that file is such a jump (docs/design.md)
}

}  // namespace
}  // namespace umbra
