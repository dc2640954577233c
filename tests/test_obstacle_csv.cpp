// The object-list reader (engine/io obstacle_csv): rows to obstacles, the
// lenient cases (gaps, size jitter, unknown types) and the rejected ones;
// a real scenario's obstacles written as an object list replay the same.
#include <cstdio>
#include <sstream>

#include <gtest/gtest.h>

#include "test_util.hpp"
#include "umbra/commonroad.hpp"
#include "umbra/error.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/obstacle_csv.hpp"
#include "umbra/replay.hpp"

namespace umbra {
namespace {

constexpr const char* kHeader = "step,id,type,x,y,orientation,length,width,velocity";

std::vector<Obstacle> read(const std::string& body, std::vector<std::string>& warnings,
                           const ObstacleCsvLimits& lim = {}) {
  std::istringstream in(body);
  return read_obstacle_csv(in, "list.csv", warnings, lim);
}

// The message of the InputError that reading `body` throws ("" if none).
std::string error_of(const std::string& body, const ObstacleCsvLimits& lim = {}) {
  std::vector<std::string> w;
  try {
    read(body, w, lim);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ObstacleCsv, RowsBecomeObstaclesByIdWithTheirPoses) {
  std::vector<std::string> w;
  const auto obs = read(std::string(kHeader) +
                            "\n0,7,car,0,0,0,4.5,1.8,10\n0,3,Pedestrian,5,5,1.5,0.6,0.6,1\n"
                            "1,7,car,1,0,0,4.5,1.8,10\n2,7,car,2,0.5,0.1,4.5,1.8,10\n",
                        w);
  ASSERT_EQ(obs.size(), 2u);
  EXPECT_TRUE(w.empty());
  // Sorted by id; a single row is static, several rows dynamic.
  EXPECT_EQ(obs[0].id, 3);
  EXPECT_EQ(obs[0].type, ObstacleType::Pedestrian);
  EXPECT_EQ(obs[0].role, ObstacleRole::Static);
  ASSERT_TRUE(obs[0].pose_at(50));
  EXPECT_DOUBLE_EQ(obs[0].pose_at(50)->position.x(), 5.0);
  const Obstacle& car = obs[1];
  EXPECT_EQ(car.role, ObstacleRole::Dynamic);
  EXPECT_EQ(car.first_step(), 0);
  EXPECT_EQ(car.last_step(), 2);
  ASSERT_TRUE(car.pose_at(2));
  EXPECT_DOUBLE_EQ(car.pose_at(2)->position.y(), 0.5);
  EXPECT_DOUBLE_EQ(car.pose_at(2)->orientation_rad, 0.1);
  EXPECT_FALSE(car.pose_at(3));
  ASSERT_EQ(car.shape.size(), 1u);
  EXPECT_EQ(car.shape[0].kind, ShapePrimitive::Kind::Rectangle);
  EXPECT_DOUBLE_EQ(car.shape[0].length_m, 4.5);
  EXPECT_DOUBLE_EQ(car.shape[0].width_m, 1.8);
  EXPECT_EQ(car.line, 2);  // its first row
}

TEST(ObstacleCsv, CirclesAndPolygonsInOptionalColumns) {
  std::vector<std::string> w;
  const auto obs = read(std::string(kHeader) +
                            ",radius,polygon\n0,1,pedestrian,0,0,0,0,0,1,0.4,\n"
                            "0,2,unknown,10,0,0,0,0,0,,-1 -1;1 -1;0 2\n",
                        w);
  ASSERT_EQ(obs.size(), 2u);
  EXPECT_EQ(obs[0].shape[0].kind, ShapePrimitive::Kind::Circle);
  EXPECT_DOUBLE_EQ(obs[0].shape[0].radius_m, 0.4);
  EXPECT_EQ(obs[1].shape[0].kind, ShapePrimitive::Kind::Polygon);
  ASSERT_EQ(obs[1].shape[0].points.size(), 3u);
  EXPECT_EQ(obs[1].shape[0].points[2], Vec2(0, 2));
  // The polygon is in the obstacle's frame: its footprint moves with it.
  const Shape f = obs[1].footprint_at(0);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_DOUBLE_EQ(f[0].points[2].x(), 10.0);
  EXPECT_DOUBLE_EQ(f[0].points[2].y(), 2.0);
}

TEST(ObstacleCsv, GapsAreInterpolatedAndWarnedOnce) {
  std::vector<std::string> w;
  const auto obs =
      read(std::string(kHeader) + "\n0,1,car,0,0,0,4,2,10\n4,1,car,4,0,0,4,2,10\n6,1,car,6,0,0,4,2,10\n", w);
  ASSERT_EQ(obs.size(), 1u);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("list.csv:2: obstacle 1 skips 4 time steps"), std::string::npos) << w[0];
  ASSERT_TRUE(obs[0].pose_at(2));
  EXPECT_DOUBLE_EQ(obs[0].pose_at(2)->position.x(), 2.0);
  EXPECT_DOUBLE_EQ(obs[0].pose_at(5)->position.x(), 5.0);
}

TEST(ObstacleCsv, SizeJitterKeepsTheLargestBoxWithAWarning) {
  std::vector<std::string> w;
  const auto obs = read(
      std::string(kHeader) + "\n0,1,car,0,0,0,4.5,1.8,10\n1,1,car,1,0,0,4.52,1.8,10\n2,1,car,2,0,0,4.9,2.0,10\n", w);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("list.csv:4: obstacle 1 changes its shape"), std::string::npos) << w[0];
  EXPECT_DOUBLE_EQ(obs[0].shape[0].length_m, 4.9);
  EXPECT_DOUBLE_EQ(obs[0].shape[0].width_m, 2.0);
}

TEST(ObstacleCsv, UnknownTypeReadsAsUnknownWithAWarning) {
  std::vector<std::string> w;
  const auto obs = read(std::string(kHeader) + "\n0,1,hovercraft,0,0,0,4,2,0\n", w);
  EXPECT_EQ(obs[0].type, ObstacleType::Unknown);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("list.csv:2: unknown obstacle type \"hovercraft\""), std::string::npos) << w[0];
}

TEST(ObstacleCsv, UnusableFilesNameTheLine) {
  const std::string h = kHeader;
  EXPECT_NE(error_of("").find("list.csv:1: empty obstacle CSV"), std::string::npos);
  EXPECT_NE(error_of("step,id,type,x,y\n").find("list.csv:1: obstacle CSV header lacks the column 'orientation'"),
            std::string::npos);
  EXPECT_NE(error_of(h + "\n").find("no rows"), std::string::npos);
  EXPECT_NE(error_of(h + "\n0,1,car,zero,0,0,4,2,0\n").find("list.csv:2: 'x' value 'zero' is not a number"),
            std::string::npos);
  EXPECT_NE(error_of(h + "\n0,1,car,0,0,0,4,2\n").find("list.csv:2: missing value for 'velocity'"), std::string::npos);
  EXPECT_NE(
      error_of(h + "\n1,1,car,0,0,0,4,2,0\n1,1,car,0,0,0,4,2,0\n").find("list.csv:3: obstacle 1: steps must increase"),
      std::string::npos);
  EXPECT_NE(error_of(h + "\n-1,1,car,0,0,0,4,2,0\n").find("list.csv:2: 'step' must be a whole number"),
            std::string::npos);
  EXPECT_NE(error_of(h + "\n0,1.5,car,0,0,0,4,2,0\n").find("list.csv:2: 'id' must be a whole number"),
            std::string::npos);
  EXPECT_NE(error_of(h + "\n0,1,car,0,0,0,0,2,0\n").find("list.csv:2: length and width must be positive"),
            std::string::npos);
  EXPECT_NE(error_of(h + "\n0,1,car,1e9,0,0,4,2,0\n").find("list.csv:2: absurd obstacle position"), std::string::npos);
  EXPECT_NE(error_of(h + "\n0,1,car,0,0,inf,4,2,0\n").find("'orientation' is not a finite number"), std::string::npos);
  EXPECT_NE(error_of(h + ",radius\n0,1,car,0,0,0,4,2,0,-1\n").find("list.csv:2: 'radius' must not be negative"),
            std::string::npos);
  EXPECT_NE(error_of(h + ",polygon\n0,1,car,0,0,0,4,2,0,0 0;1 1\n").find("list.csv:2: polygon needs at least 3"),
            std::string::npos);
  EXPECT_NE(error_of(h + ",polygon\n0,1,car,0,0,0,4,2,0,0 0;1 x;2 2\n").find("polygon vertex '1 x'"),
            std::string::npos);
  ObstacleCsvLimits lim;
  lim.max_obstacles = 2;
  EXPECT_NE(error_of(h + "\n0,1,car,0,0,0,4,2,0\n0,2,car,0,0,0,4,2,0\n0,3,car,0,0,0,4,2,0\n", lim)
                .find("list.csv:4: more than 2 obstacles"),
            std::string::npos);
  lim = {};
  lim.max_rows = 1;
  EXPECT_NE(error_of(h + "\n0,1,car,0,0,0,4,2,0\n1,1,car,0,0,0,4,2,0\n", lim).find("list.csv:3: more than 1 rows"),
            std::string::npos);
  std::vector<std::string> w;
  EXPECT_THROW(read_obstacle_csv(std::string("/nonexistent/list.csv"), w), InputError);
}

TEST(ObstacleCsv, AddingAnUsedIdIsAnError) {
  Scenario sc;
  sc.file = "scene.xml";
  Obstacle a;
  a.id = 5;
  a.line = 12;
  sc.obstacles.push_back(a);
  Obstacle b;
  b.id = 5;
  b.line = 3;
  try {
    add_obstacles(sc, {b}, "list.csv");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("list.csv:3: obstacle id 5 is already used in scene.xml (line 12)"),
              std::string::npos)
        << e.what();
  }
  b.id = 6;
  add_obstacles(sc, {b}, "list.csv");
  EXPECT_EQ(sc.obstacles.size(), 2u);
}

// A shared scenario's box obstacles written as an object list, read back
// and replayed in place of the file's: the same visible obstacles and areas.
TEST(ObstacleCsv, AnObjectListOfARealScenarioReplaysTheSame) {
  UMBRA_REQUIRE_SHARED();
  const Scenario original = read_commonroad_file(test::shared_scenarios() +
                                                 "/OcclusionAwareMotionPlanning/evaluation_occlusion_tracking/"
                                                 "DEU_Wolfsburg-5_1_T-3.xml");
  std::ostringstream csv;
  csv << kHeader << "\n";
  csv.precision(17);
  int boxes = 0;
  for (const Obstacle& o : original.obstacles) {
    if (o.shape.size() != 1 || o.shape[0].kind != ShapePrimitive::Kind::Rectangle || o.trajectory.empty()) continue;
    ++boxes;
    for (int t = o.first_step(); t <= o.last_step(); ++t)
      if (const auto p = o.pose_at(t))
        csv << t << "," << o.id << "," << to_string(o.type) << "," << p->position.x() << "," << p->position.y() << ","
            << p->orientation_rad << "," << o.shape[0].length_m << "," << o.shape[0].width_m << "," << p->velocity_mps
            << "\n";
  }
  ASSERT_GE(boxes, 10);
  Scenario from_list = original;
  std::erase_if(from_list.obstacles, [](const Obstacle& o) {
    return o.shape.size() == 1 && o.shape[0].kind == ShapePrimitive::Kind::Rectangle && !o.trajectory.empty();
  });
  std::istringstream in(csv.str());
  add_obstacles(from_list, read_obstacle_csv(in, "list.csv", from_list.warnings), "list.csv");
  // Same obstacle order as the original (the replay's slots follow it).
  std::sort(from_list.obstacles.begin(), from_list.obstacles.end(),
            [](const Obstacle& a, const Obstacle& b) { return a.id < b.id; });
  Scenario sorted = original;
  std::sort(sorted.obstacles.begin(), sorted.obstacles.end(),
            [](const Obstacle& a, const Obstacle& b) { return a.id < b.id; });
  const RoadNetwork net(sorted);
  EngineConfig cfg;
  cfg.resolution_m = 0.5;
  GridOcclusion ga(net, cfg, sorted.dt_s, "a"), gb(net, cfg, sorted.dt_s, "b");
  Replay ra(sorted, ga), rb(from_list, gb);
  const EgoState ego{*sorted.planning_problems.front().initial_state.position, 0.0, 0.0};
  int seen = 0;
  for (int t = 0; t < 60; ++t) {
    const StepResult a = ra.step(t, ego), b = rb.step(t, ego);
    EXPECT_EQ(a.visible_obstacles, b.visible_obstacles) << "step " << t;
    EXPECT_NEAR(a.visible_area_m2, b.visible_area_m2, 1e-6) << "step " << t;
    EXPECT_NEAR(a.occluded_area_m2, b.occluded_area_m2, 1e-6) << "step " << t;
    seen += a.visible_obstacles;
  }
  EXPECT_GT(seen, 0);  // the comparison saw obstacles
}

}  // namespace
}  // namespace umbra
