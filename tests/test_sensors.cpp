// Several sensors on the ego (EngineConfig::sensors): the YAML list and its
// errors, the union of what the sensors see in closed-form cases (grid and
// polygon), per-sensor "inside an occluder", the single default sensor,
// agreement of the variants, determinism and allocation-free steps.
#include <atomic>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "model_rig.hpp"
#include "test_util.hpp"
#include "umbra/commonroad.hpp"
#include "umbra/config.hpp"
#include "umbra/config_yaml.hpp"
#include "umbra/error.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/polygon_occlusion.hpp"
#include "umbra/replay.hpp"
#include "umbra/route.hpp"

#include "alloc_count.hpp"

namespace umbra {
namespace {

// The message of the InputError that reading `yaml` throws ("" when none).
std::string yaml_error(const std::string& yaml) {
  try {
    config_from_yaml_string(yaml, "s.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(SensorsConfig, YamlListReadsAndRoundTrips) {
  const EngineConfig c = config_from_yaml_string(
      "sensor_range_m: 40\n"
      "sensors:\n"
      "  - {x_m: 3.5, y_m: 0, range_m: 80, fov_deg: 120}\n"
      "  - x_m: -1\n"
      "    y_m: 0.75\n"
      "    yaw_rad: 3.141592653589793\n"
      "    range_m: 30\n",
      "s.yaml");
  ASSERT_EQ(c.sensors.size(), 2u);
  EXPECT_EQ(c.sensors[0].x_m, 3.5);
  EXPECT_EQ(c.sensors[0].yaw_rad, 0.0);
  EXPECT_EQ(c.sensors[0].range_m, 80.0);
  EXPECT_EQ(c.sensors[0].fov_deg, 120.0);
  EXPECT_EQ(c.sensors[1].y_m, 0.75);
  EXPECT_EQ(c.sensors[1].yaw_rad, M_PI);
  EXPECT_EQ(c.sensors[1].fov_deg, 360.0);  // omitted: SensorMount's default, not sensor_fov_deg
  // A non-empty list replaces the single sensor: sensor_range_m is not used.
  EXPECT_EQ(effective_sensors(c).size(), 2u);
  EXPECT_DOUBLE_EQ(sensor_reach_m(c), 3.5 + 80.0);
  // Printed and read back: the same list, exactly.
  const EngineConfig back = config_from_yaml_string(config_to_yaml(c), "round.yaml");
  ASSERT_EQ(back.sensors.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back.sensors[i].x_m, c.sensors[i].x_m);
    EXPECT_EQ(back.sensors[i].y_m, c.sensors[i].y_m);
    EXPECT_EQ(back.sensors[i].yaw_rad, c.sensors[i].yaw_rad);
    EXPECT_EQ(back.sensors[i].range_m, c.sensors[i].range_m);
    EXPECT_EQ(back.sensors[i].fov_deg, c.sensors[i].fov_deg);
  }
  EXPECT_EQ(config_to_yaml(back), config_to_yaml(c));
}

TEST(SensorsConfig, DefaultIsOneSensorFromRangeAndFov) {
  EngineConfig c;
  EXPECT_TRUE(c.sensors.empty());
  EXPECT_NE(config_to_yaml(c).find("\nsensors: []  # "), std::string::npos);
  c.sensor_range_m = 42;
  c.sensor_fov_deg = 90;
  const std::vector<SensorMount> s = effective_sensors(c);
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].x_m, 0.0);
  EXPECT_EQ(s[0].y_m, 0.0);
  EXPECT_EQ(s[0].yaw_rad, 0.0);
  EXPECT_EQ(s[0].range_m, 42.0);
  EXPECT_EQ(s[0].fov_deg, 90.0);
  EXPECT_EQ(config_from_yaml_string("sensors: []\n", "s.yaml").sensors.size(), 0u);
  EXPECT_EQ(config_from_yaml_string("sensors:\n", "s.yaml").sensors.size(), 0u);
}

TEST(SensorsConfig, BadListsAreInputErrorsWithTheirLine) {
  EXPECT_EQ(yaml_error("sensors:\n  - {range_m: 0}\n").rfind("s.yaml:2: a sensor's range_m", 0), 0u);
  EXPECT_EQ(yaml_error("threads: 1\nsensors:\n  - {range_m: 10}\n  - {fov_deg: 361}\n").rfind("s.yaml:4: ", 0), 0u);
  EXPECT_NE(yaml_error("sensors:\n  - {fov_deg: 0}\n").find("fov_deg must be in (0, 360]"), std::string::npos);
  EXPECT_NE(yaml_error("sensors:\n  - {fov_deg: .nan}\n").find("fov_deg"), std::string::npos);
  EXPECT_NE(yaml_error("sensors:\n  - {x_m: .inf}\n").find("x_m and y_m must be finite"), std::string::npos);
  EXPECT_NE(yaml_error("sensors:\n  - {y_m: 1000}\n").find("within 100"), std::string::npos);
  EXPECT_NE(yaml_error("sensors:\n  - {yaw_rad: .nan}\n").find("yaw_rad"), std::string::npos);
  EXPECT_EQ(
      yaml_error("sensors:\n  - {x_m: 1,\n     height_m: 2}\n").rfind("s.yaml:3: unknown sensor key 'height_m'", 0),
      0u);
  EXPECT_EQ(yaml_error("sensors:\n  - {x_m: ahead}\n").rfind("s.yaml:2: bad value for sensor key 'x_m'", 0), 0u);
  EXPECT_EQ(yaml_error("sensors: 3\n").rfind("s.yaml:1: sensors must be a list", 0), 0u);
  EXPECT_EQ(yaml_error("sensors:\n  - 3\n").rfind("s.yaml:2: a sensor must be a mapping", 0), 0u);
  std::string nine = "sensors:\n";
  for (int i = 0; i < 9; ++i) nine += "  - {x_m: " + std::to_string(i) + "}\n";
  EXPECT_NE(yaml_error(nine).find("at most 8 sensors, not 9"), std::string::npos);
  // Filled in code: check_config (and so every model's constructor) rejects them too.
  EngineConfig c;
  c.sensors.assign(kMaxSensors + 1, SensorMount{});
  EXPECT_THROW(check_config(c, "code"), InputError);
  c.sensors.assign(1, SensorMount{0, 0, 0, -1, 360});
  EXPECT_THROW(check_config(c, "code"), InputError);
  c.sensors.assign(kMaxSensors, SensorMount{});
  EXPECT_NO_THROW(check_config(c, "code"));
}

TEST(SensorsConfig, PoseMountsOnTheEgo) {
  const EgoState ego{{10, 20}, M_PI / 2, 0};
  const SensorPose p = sensor_pose(ego, SensorMount{2, 1, 0.25, 60, 360});
  // x forward (+y in the world at 90 deg), y left (-x in the world).
  EXPECT_NEAR(p.position.x(), 9, 1e-12);
  EXPECT_NEAR(p.position.y(), 22, 1e-12);
  EXPECT_DOUBLE_EQ(p.heading_rad, M_PI / 2 + 0.25);
  const SensorPose c = sensor_pose(ego, SensorMount{});
  EXPECT_EQ(c.position, ego.position);  // exactly: the single default sensor is the ego's
  EXPECT_EQ(c.heading_rad, ego.orientation_rad);
}

template <class Model>
using Rig = test::ModelRig<Model>;

// A 4 m lane along x with a wall across it at x in [-8, -6]. The front
// sensor (mount x = 1) sees x >= -6, the rear one (mount x = -12, looking
// back) x <= -8, each within its 30 m disc: the visible area integrates the
// chords of both discs over those x.
constexpr double kWallRangeM = 30;
EngineConfig wall_config() {
  EngineConfig cfg;
  cfg.resolution_m = 0.1;
  cfg.tracking = false;
  cfg.sensors = {{1, 0, 0, kWallRangeM, 360}, {-12, 0, M_PI, kWallRangeM, 360}};
  return cfg;
}
std::string wall_scenario() { return test::straight_scenario({{-50, 100, -2, 2, "urban", 0}}, {{-7, 0, 2, 5}}); }

double wall_closed_form_visible_m2() {
  auto chord = [](double x, double sx) {
    const double d = x - sx;
    return std::abs(d) >= kWallRangeM ? 0.0 : std::min(2.0, std::sqrt(kWallRangeM * kWallRangeM - d * d)) * 2;
  };
  double a = 0;
  const double dx = 1e-4;
  for (double x = -50 + dx / 2; x < 100; x += dx) a += (x >= -6 ? chord(x, 1) : x <= -8 ? chord(x, -12) : 0) * dx;
  return a;
}

TEST(SensorsGrid, RearSensorSeesWhatTheWallHidesFromTheFront) {
  Rig<GridOcclusion> rig(wall_scenario(), wall_config());
  const StepResult r = rig.step(0, {{0, 0}, 0, 0});
  const double expected = wall_closed_form_visible_m2();
  EXPECT_NEAR(r.visible_area_m2, expected, 0.01 * expected);
  EXPECT_EQ(r.visible_obstacles, 1);
  EXPECT_TRUE(rig.eng->point_visible({20, 0}));    // front only
  EXPECT_TRUE(rig.eng->point_visible({-20, 1}));   // rear only, behind the wall for the front
  EXPECT_TRUE(rig.eng->point_visible({-40, 0}));   // rear, 28 m away
  EXPECT_FALSE(rig.eng->point_visible({-7, 0}));   // under the wall
  EXPECT_FALSE(rig.eng->point_visible({-43, 0}));  // beyond the rear's range
  EXPECT_FALSE(rig.eng->point_visible({32, 0}));   // beyond the front's
  // The same cells by their bits: lane 0, row of x = -20 (0.1 m rows from x = -50).
  const LaneGrid& g = rig.eng->grids()[0];
  EXPECT_TRUE(rig.eng->visible(g, 300, g.cols / 2));
  EXPECT_FALSE(rig.eng->visible(g, 430, g.cols / 2));  // x = -7
  // Without the rear sensor the region behind the wall is hidden.
  EngineConfig front = wall_config();
  front.sensors.pop_back();
  Rig<GridOcclusion> one(wall_scenario(), front);
  const StepResult r1 = one.step(0, {{0, 0}, 0, 0});
  EXPECT_FALSE(one.eng->point_visible({-20, 1}));
  EXPECT_FALSE(one.eng->visible(one.eng->grids()[0], 300, g.cols / 2));
  EXPECT_LT(r1.visible_area_m2, r.visible_area_m2 - 100);
}

TEST(SensorsPolygon, RearSensorSeesWhatTheWallHidesFromTheFront) {
  Rig<PolygonOcclusion> rig(wall_scenario(), wall_config());
  const StepResult r = rig.step(0, {{0, 0}, 0, 0});
  const double expected = wall_closed_form_visible_m2();
  EXPECT_NEAR(r.visible_area_m2, expected, 0.01 * expected);
  EXPECT_EQ(r.visible_obstacles, 1);
}

// Two 60 deg sensors at the ego centre, forward and backward, on a 40 m wide
// road: two sectors of radius 30 m (entirely on the road), nothing sideways.
TEST(SensorsGrid, ForwardAndBackwardWedgesOnly) {
  EngineConfig cfg;
  cfg.tracking = false;
  cfg.sensors = {{0, 0, 0, 30, 60}, {0, 0, M_PI, 30, 60}};
  const std::string xml = test::straight_scenario({{-40, 40, -20, 20, "urban", 0}});
  Rig<GridOcclusion> rig(xml, cfg);
  const StepResult r = rig.step(0, {{0, 0}, 0, 0});
  const double sectors = 2 * (60.0 / 360.0) * M_PI * 30 * 30;
  EXPECT_NEAR(r.visible_area_m2, sectors, 0.01 * sectors);
  EXPECT_TRUE(rig.eng->point_visible({20, 0}));
  EXPECT_TRUE(rig.eng->point_visible({-20, 0}));
  EXPECT_TRUE(rig.eng->point_visible({20, 10}));    // 26.6 deg off the heading
  EXPECT_TRUE(rig.eng->point_visible({-20, -10}));  // 26.6 deg off the rear heading
  EXPECT_FALSE(rig.eng->point_visible({20, 15}));   // 36.9 deg
  EXPECT_FALSE(rig.eng->point_visible({0, 15}));
  EXPECT_FALSE(rig.eng->point_visible({0, -15}));
  EXPECT_FALSE(rig.eng->point_visible({-10, 10}));  // 45 deg off the rear heading
  Rig<PolygonOcclusion> poly(xml, cfg);
  EXPECT_NEAR(poly.step(0, {{0, 0}, 0, 0}).visible_area_m2, r.visible_area_m2, 0.01 * sectors);
}

// A box around the ego centre holds the centre sensor, not the one mounted
// 5 m ahead: it occludes nothing for the first and shadows x < -1 for the
// second.
TEST(SensorsGrid, InsideAnOccluderCountsPerSensor) {
  const std::string xml = test::straight_scenario({{-30, 30, -2, 2, "urban", 0}}, {{0, 0, 2, 2}});
  EngineConfig ahead;
  ahead.tracking = false;
  ahead.sensors = {{5, 0, 0, 60, 360}};
  Rig<GridOcclusion> b(xml, ahead);
  const StepResult rb = b.step(0, {{0, 0}, 0, 0});
  EXPECT_EQ(rb.sensor_inside, -1);
  EXPECT_FALSE(b.eng->point_visible({-10, 0}));
  EngineConfig both = ahead;
  both.sensors.insert(both.sensors.begin(), SensorMount{0, 0, 0, 60, 360});
  Rig<GridOcclusion> ab(xml, both);
  const StepResult rab = ab.step(0, {{0, 0}, 0, 0});
  EXPECT_EQ(rab.sensor_inside, 0);
  EXPECT_TRUE(ab.eng->point_visible({-10, 0}));
  EXPECT_EQ(rab.visible_obstacles, 1);
  Rig<PolygonOcclusion> pb(xml, ahead), pab(xml, both);
  EXPECT_NEAR(pb.step(0, {{0, 0}, 0, 0}).visible_area_m2, rb.visible_area_m2, 0.01 * rb.visible_area_m2);
  EXPECT_NEAR(pab.step(0, {{0, 0}, 0, 0}).visible_area_m2, rab.visible_area_m2, 0.01 * rab.visible_area_m2);
}

// Steps of a replay along the scenario's route (the ego at its initial speed):
// each step's result and, for the grid, its visible and occluded bits.
struct RouteRun {
  std::vector<StepResult> res;
  std::vector<std::vector<std::uint64_t>> bits;
};
template <class Model>
RouteRun run_route(const std::string& file, const EngineConfig& cfg, int steps) {
  Scenario sc = read_commonroad_file(file);
  RoadNetwork net(sc);
  Model m(net, cfg, sc.dt_s, file);
  m.set_obstacle_capacity(sc.obstacles.size());
  const PlanningProblem& pp = sc.planning_problems.at(0);
  const Route route = plan_route(net, pp, file);
  const auto s0 = route.reference.project(*pp.initial_state.position);
  const double v = std::max(1.0, pp.initial_state.velocity_mps->mid());
  Outlines occ, targets;
  reserve_for(sc, occ);
  reserve_for(sc, targets);
  RouteRun out;
  for (int t = 0; t < steps; ++t) {
    const double s = s0->s + v * sc.dt_s * t;
    if (s > route.reference.length()) break;
    scenario_occluders(sc, t, m.origin(), false, occ, targets);
    out.res.push_back(m.step(t, {route.reference.point(s), route.reference.heading(s), v}, occ, targets));
    if constexpr (std::is_same_v<Model, GridOcclusion>) {
      std::vector<std::uint64_t> b(m.visible_bits().begin(), m.visible_bits().end());
      b.insert(b.end(), m.occluded_bits().begin(), m.occluded_bits().end());
      out.bits.push_back(std::move(b));
    }
  }
  return out;
}

// A front sensor with a 120 deg field and a rear one with a shorter range.
EngineConfig two_sensor_config() {
  EngineConfig cfg;
  cfg.sensors = {{2.0, 0.0, 0.0, 50.0, 120.0}, {-1.0, 0.5, M_PI, 30.0, 200.0}};
  return cfg;
}

void expect_same_results(const RouteRun& a, const RouteRun& b) {
  ASSERT_EQ(a.res.size(), b.res.size());
  for (std::size_t i = 0; i < a.res.size(); ++i) {
    EXPECT_EQ(a.res[i].visible_area_m2, b.res[i].visible_area_m2) << i;
    EXPECT_EQ(a.res[i].occluded_area_m2, b.res[i].occluded_area_m2) << i;
    EXPECT_EQ(a.res[i].occluded_area_all_m2, b.res[i].occluded_area_all_m2) << i;
    EXPECT_EQ(a.res[i].memoryless_occluded_area_m2, b.res[i].memoryless_occluded_area_m2) << i;
    EXPECT_EQ(a.res[i].visible_obstacles, b.res[i].visible_obstacles) << i;
    EXPECT_EQ(a.res[i].sensor_inside, b.res[i].sensor_inside) << i;
  }
  EXPECT_TRUE(a.bits == b.bits);
}

// The default (no list) and the same sensor listed explicitly take the same
// path: bit-identical, grid and polygon.
TEST(SensorsGrid, ListedDefaultSensorEqualsTheImplicitOne) {
  const std::string f = test::default_scenario();
  EngineConfig implicit;
  implicit.sensor_range_m = 45;
  implicit.sensor_fov_deg = 150;
  EngineConfig listed = implicit;
  listed.sensors = {{0, 0, 0, 45, 150}};
  expect_same_results(run_route<GridOcclusion>(f, implicit, 40), run_route<GridOcclusion>(f, listed, 40));
  expect_same_results(run_route<PolygonOcclusion>(f, implicit, 10), run_route<PolygonOcclusion>(f, listed, 10));
}

TEST(SensorsGrid, SameResultForAnyThreadCount) {
  UMBRA_REQUIRE_SHARED();
  const std::string f = test::evaluation_scenarios().at(1);
  EngineConfig c1 = two_sensor_config(), c2 = two_sensor_config();
  c1.threads = 1;
  c2.threads = 2;
  const RouteRun a = run_route<GridOcclusion>(f, c1, 60), b = run_route<GridOcclusion>(f, c2, 60);
  ASSERT_FALSE(a.res.empty());
  expect_same_results(a, b);
}

// Two sensors see more than the front one alone and never less than either.
TEST(SensorsGrid, UnionSeesAtLeastEachSensor) {
  const std::string f = test::default_scenario();
  EngineConfig front, rear;
  front.tracking = rear.tracking = false;
  EngineConfig both = two_sensor_config();
  both.tracking = false;
  front.sensors = {both.sensors[0]};
  rear.sensors = {both.sensors[1]};
  const RouteRun a = run_route<GridOcclusion>(f, front, 30), b = run_route<GridOcclusion>(f, rear, 30),
                 u = run_route<GridOcclusion>(f, both, 30);
  ASSERT_EQ(a.res.size(), u.res.size());
  double gain = 0;
  for (std::size_t i = 0; i < u.res.size(); ++i) {
    EXPECT_GE(u.res[i].visible_area_m2, a.res[i].visible_area_m2 - 1e-6) << i;
    EXPECT_GE(u.res[i].visible_area_m2, b.res[i].visible_area_m2 - 1e-6) << i;
    EXPECT_LE(u.res[i].visible_area_m2, a.res[i].visible_area_m2 + b.res[i].visible_area_m2 + 1e-6) << i;
    gain += u.res[i].visible_area_m2 - a.res[i].visible_area_m2;
  }
  EXPECT_GT(gain, 0);
}

TEST(SensorsPolygon, AgreesWithGridWithTwoSensors) {
  std::vector<std::string> files = {test::default_scenario()};
  if (std::filesystem::exists(test::tjunction())) files.push_back(test::tjunction());
  else test::note_missing_shared();
  for (const std::string& f : files) {
    SCOPED_TRACE(f);
    const RouteRun g = run_route<GridOcclusion>(f, two_sensor_config(), 20);
    const RouteRun p = run_route<PolygonOcclusion>(f, two_sensor_config(), 20);
    ASSERT_EQ(g.res.size(), p.res.size());
    ASSERT_FALSE(g.res.empty());
    double gv = 0, pv = 0;
    for (std::size_t i = 0; i < g.res.size(); ++i) {
      EXPECT_NEAR(g.res[i].visible_area_m2, p.res[i].visible_area_m2, 0.01 * p.res[i].visible_area_m2) << i;
      gv += g.res[i].visible_area_m2;
      pv += p.res[i].visible_area_m2;
    }
    EXPECT_NEAR(gv, pv, 0.005 * pv);
  }
}

TEST(SensorsGrid, StepAllocatesNothingInSteadyStateWithTwoSensors) {
  UMBRA_REQUIRE_SHARED();
  test::expect_grid_steps_allocate_nothing(two_sensor_config());
}

}  // namespace
}  // namespace umbra
