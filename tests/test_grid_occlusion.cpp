// The grid engine: analytic cases, tracking semantics, determinism,
// allocation-free steps, union areas and static occluders.
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <new>

#include <geos_c.h>
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include "alloc_count.hpp"
#include "model_rig.hpp"
#include "test_util.hpp"
#include "umbra/commonroad.hpp"
#include "umbra/error.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/octomap.hpp"
#include "umbra/replay.hpp"
#include "umbra/route.hpp"

namespace umbra::test {

void expect_grid_steps_allocate_nothing(const EngineConfig& config) {
  const std::string f = test::evaluation_scenarios().at(1);
  Scenario sc = read_commonroad_file(f);
  RoadNetwork net(sc);
  for (int threads : {1, 2}) {
    EngineConfig cfg = config;
    cfg.threads = threads;
    GridOcclusion eng(net, cfg, sc.dt_s);
    eng.set_obstacle_capacity(sc.obstacles.size());
    Outlines occ, targets;
    reserve_for(sc, occ);
    reserve_for(sc, targets);
    const Vec2 ego = net.lane(0).frame.point(1.0);
    for (int t = 0; t < 5; ++t) {
      scenario_occluders(sc, t, eng.origin(), false, occ, targets);
      eng.step(t, {ego, 0, 5}, occ, targets);
    }
    const long before = g_allocations.load();
    for (int t = 5; t < 60; ++t) {
      scenario_occluders(sc, t, eng.origin(), false, occ, targets);
      eng.step(t, {ego + Vec2(0.5 * t, 0), 0.01 * t, 5}, occ, targets);
      (void)eng.point_visible(ego);
    }
    EXPECT_EQ(g_allocations.load() - before, 0) << threads << " thread(s)";
  }
}

}  // namespace umbra::test

namespace umbra {
namespace {

// umbra's first tracking model, as before the disc model: fronts along s
// only, no inflow, no re-initialisation (the tests of its semantics use it).
EngineConfig along_s_config() {
  EngineConfig cfg;
  cfg.tracking_model = "along_s";
  cfg.inflow = false;
  cfg.reinit = "none";
  return cfg;
}

struct Rig : test::ModelRig<GridOcclusion> {
  using ModelRig::ModelRig;
  // Largest and smallest s of occluded cells on lane `lane`.
  std::pair<double, double> occluded_extent(int lane) const {
    const LaneGrid& g = eng->grids()[static_cast<std::size_t>(lane)];
    double lo = 1e9, hi = -1e9;
    for (int r = 0; r < g.rows; ++r)
      for (int c = 0; c < g.cols; ++c)
        if (eng->occluded(g, r, c)) {
          lo = std::min(lo, r * g.ds_m);
          hi = std::max(hi, (r + 1) * g.ds_m);
        }
    return {lo, hi};
  }
};

// Straight lane y in [-2, 2], sensor at the origin, a box x in [20, 22],
// y in [0.5, 2.5]: the hidden part of the lane has a closed form.
TEST(GridOcclusion, StraightLaneBoxOccluderMatchesClosedForm) {
  EngineConfig cfg;
  cfg.resolution_m = 0.1;
  Rig rig(test::straight_scenario({{-10, 100, -2, 2, "urban", 0}}, {{21, 1.5, 2, 2}}), cfg);
  StepResult r = rig.step(0, {0, 0});
  const double R = cfg.sensor_range_m;
  // In-range lane area and hidden area by fine 1D integration over x.
  double in_range = 0, hidden = 0;
  const double dx = 1e-4;
  for (double x = -10 + dx / 2; x < 100; x += dx) {
    if (std::abs(x) >= R) continue;
    const double ymax = std::sqrt(R * R - x * x);
    const double y0 = std::max(-2.0, -ymax), y1 = std::min(2.0, ymax);
    if (y1 <= y0) continue;
    in_range += (y1 - y0) * dx;
    double h0 = 1, h1 = 0;  // hidden y interval at this x
    if (x >= 20 && x <= 22) {
      h0 = 0.5;
      h1 = 2.0;
    } else if (x > 22) {
      h0 = 0.5 * x / 22.0;
      h1 = 2.0;
    }
    h0 = std::max(h0, y0);
    h1 = std::min(h1, y1);
    if (h1 > h0) hidden += (h1 - h0) * dx;
  }
  const double visible = in_range - hidden;
  EXPECT_NEAR(r.visible_area_m2, visible, 0.01 * visible);
  EXPECT_NEAR(r.occluded_area_m2, hidden, 0.01 * hidden);
  EXPECT_NEAR(r.memoryless_occluded_area_m2, hidden, 0.01 * hidden);
  EXPECT_EQ(r.visible_obstacles, 1);
  // Whole lane: the road area is the lanelet's, exactly (cells tile it).
  EXPECT_NEAR(rig.eng->road_area_m2(), 110 * 4, 1e-2);
}

// A seed made by a small box's shadow at step 0; afterwards the ego is far
// away so nothing is seen and the seed only propagates.
TEST(GridOcclusion, SeedFrontHasNoDrift) {
  EngineConfig cfg = along_s_config();
  cfg.sensor_range_m = 1000;  // the whole lane in range at step 0
  Rig rig(test::straight_scenario({{-100, 400, -2, 2, "urban", 0}}, {{0, -19.5, 1, 1}}), cfg);
  rig.step(0, {0, -30});
  auto [lo0, hi0] = rig.occluded_extent(0);
  ASSERT_LT(hi0 - lo0, 5.0);  // a seed, not the whole lane
  const double v = cfg.speed_urban_mps, ds = rig.eng->grids()[0].ds_m;
  for (int n = 1; n <= 300; ++n) {
    rig.step(n, {0, -5000}, false);
    auto [lo, hi] = rig.occluded_extent(0);
    const double expect = hi0 + n * v * 0.1;
    ASSERT_GE(hi, expect - 1e-6) << "behind the continuous front at step " << n;
    ASSERT_LE(hi, expect + ds + 1e-6) << "more than one cell ahead at step " << n;
    ASSERT_NEAR(lo, lo0, 1e-9) << "a road lane only grows forward";
  }
}

TEST(GridOcclusion, OverflowEntersSuccessorAndSidewalksGrowBothWays) {
  EngineConfig cfg = along_s_config();
  cfg.sensor_range_m = 1000;
  Rig rig(test::straight_scenario(
              {{-100, 2, -2, 2, "urban", 2}, {2, 100, -2, 2, "urban", 0}, {-100, 100, 2, 4, "sidewalk", 0}},
              {{0, -19.5, 1, 1}}),
          cfg);
  rig.step(0, {0, -30});
  auto [slo0, shi0] = rig.occluded_extent(2);
  ASSERT_LT(shi0 - slo0, 6.0);
  auto [l0, h0] = rig.occluded_extent(1);
  EXPECT_GT(l0, h0);  // the successor starts clear
  for (int n = 1; n <= 20; ++n) rig.step(n, {0, -5000}, false);
  auto [l1, h1] = rig.occluded_extent(1);
  EXPECT_NEAR(l1, 0.0, 1e-9);
  EXPECT_NEAR(h1, 20 * cfg.speed_urban_mps * 0.1 - (2 - 1.0), 2 * 0.25 + 0.6);
  auto [slo, shi] = rig.occluded_extent(2);
  EXPECT_NEAR(slo, slo0 - 20 * cfg.speed_sidewalk_mps * 0.1, 0.26);
  EXPECT_NEAR(shi, shi0 + 20 * cfg.speed_sidewalk_mps * 0.1, 0.26);
}

TEST(GridOcclusion, IdenticalOverlappingLaneletsCountOnce) {
  EngineConfig cfg;
  Rig one(test::straight_scenario({{0, 50, -2, 2, "urban", 0}}), cfg);
  Rig two(test::straight_scenario({{0, 50, -2, 2, "urban", 0}, {0, 50, -2, 2, "urban", 0}}), cfg);
  EXPECT_NEAR(one.eng->road_area_m2(), 200.0, 1e-3);
  EXPECT_NEAR(two.eng->road_area_m2(), one.eng->road_area_m2(), 1e-3);
  StepResult a = one.step(0, {-100, 0}), b = two.step(0, {-100, 0});
  EXPECT_NEAR(b.visible_area_m2, a.visible_area_m2, 1e-3);
  EXPECT_NEAR(b.occluded_area_all_m2, a.occluded_area_all_m2, 1e-3);
}

double geos_union_area(const RoadNetwork& net) {
  GEOSContextHandle_t ctx = GEOS_init_r();
  std::vector<GEOSGeometry*> polys;
  for (const Lane& l : net.lanes()) {
    GEOSCoordSequence* cs = GEOSCoordSeq_create_r(ctx, static_cast<unsigned>(l.polygon.size() + 1), 2);
    for (std::size_t i = 0; i <= l.polygon.size(); ++i) {
      const Vec2& p = l.polygon[i % l.polygon.size()];
      GEOSCoordSeq_setXY_r(ctx, cs, static_cast<unsigned>(i), p.x(), p.y());
    }
    GEOSGeometry* g = GEOSGeom_createPolygon_r(ctx, GEOSGeom_createLinearRing_r(ctx, cs), nullptr, 0);
    GEOSGeometry* fixed = GEOSMakeValid_r(ctx, g);
    GEOSGeom_destroy_r(ctx, g);
    polys.push_back(fixed);
  }
  GEOSGeometry* coll =
      GEOSGeom_createCollection_r(ctx, GEOS_GEOMETRYCOLLECTION, polys.data(), static_cast<unsigned>(polys.size()));
  GEOSGeometry* u = GEOSUnaryUnion_r(ctx, coll);
  double area = 0;
  GEOSArea_r(ctx, u, &area);
  GEOSGeom_destroy_r(ctx, u);
  GEOSGeom_destroy_r(ctx, coll);
  GEOS_finish_r(ctx);
  return area;
}

TEST(GridOcclusion, UnionAreaOfRealIntersectionsWithin2PercentOfExactPolygonUnion) {
  UMBRA_REQUIRE_SHARED();
  for (const std::string& f : {test::tjunction(), test::evaluation_scenarios().back()}) {
    SCOPED_TRACE(f);
    Scenario sc = read_commonroad_file(f);
    RoadNetwork net(sc);
    GridOcclusion eng(net, EngineConfig{}, sc.dt_s);
    double sum = 0;
    for (const Lane& l : net.lanes())
      sum += std::abs(0.5 * [&] {
        double a = 0;
        for (std::size_t i = 0, j = l.polygon.size() - 1; i < l.polygon.size(); j = i++)
          a += l.polygon[j].x() * l.polygon[i].y() - l.polygon[i].x() * l.polygon[j].y();
        return a;
      }());
    const double exact = geos_union_area(net);
    ASSERT_LT(exact, sum * 0.995) << "the scenario should have overlapping lanelets";
    EXPECT_NEAR(eng.road_area_m2(), exact, 0.02 * exact);
  }
}

// Runs a real scenario along its route; returns per-step results.
std::vector<StepResult> run_scenario(const std::string& file, EngineConfig cfg, int max_steps,
                                     std::vector<std::vector<std::uint64_t>>* bits = nullptr) {
  Scenario sc = read_commonroad_file(file);
  RoadNetwork net(sc);
  GridOcclusion eng(net, cfg, sc.dt_s);
  eng.set_obstacle_capacity(sc.obstacles.size());
  Route route = plan_route(net, sc.planning_problems.at(0), file);
  auto start = route.reference.project(*sc.planning_problems[0].initial_state.position);
  const double v = std::max(1.0, sc.planning_problems[0].initial_state.velocity_mps->mid());
  Outlines occ, targets;
  std::vector<StepResult> out;
  for (int t = 0; t < max_steps; ++t) {
    const double s = start->s + v * 0.1 * t;
    if (s > route.reference.length()) break;
    scenario_occluders(sc, t, eng.origin(), false, occ, targets);
    out.push_back(eng.step(t, {route.reference.point(s), route.reference.heading(s), v}, occ, targets));
    if (bits) bits->emplace_back(eng.occluded_bits().begin(), eng.occluded_bits().end());
  }
  return out;
}

TEST(GridOcclusion, TrackingNeverAboveMemorylessAndClearlyBelowOnPaperScenarios) {
  UMBRA_REQUIRE_SHARED();
  std::vector<std::string> files = test::evaluation_scenarios();
  files.push_back(test::tjunction());
  for (const std::string& f : files) {
    SCOPED_TRACE(f);
    auto res = run_scenario(f, EngineConfig{}, 400);
    double tracked = 0, memoryless = 0;
    for (const StepResult& r : res) {
      ASSERT_LE(r.occluded_area_m2, r.memoryless_occluded_area_m2 + 1e-6) << "step " << r.step;
      tracked += r.occluded_area_m2;
      memoryless += r.memoryless_occluded_area_m2;
    }
    EXPECT_LT(tracked, 0.9 * memoryless);
  }
}

TEST(GridOcclusion, AlongSSeenEmptyCellsReturnOnlyThroughPropagation) {
  UMBRA_REQUIRE_SHARED();
  std::vector<std::vector<std::uint64_t>> bits;
  EngineConfig cfg = along_s_config();
  Scenario sc = read_commonroad_file(test::tjunction());
  RoadNetwork net(sc);
  GridOcclusion eng(net, cfg, sc.dt_s);
  run_scenario(test::tjunction(), cfg, 120, &bits);
  // A newly occluded cell must have an occluded cell of the previous step at
  // most k rows upstream in its column (or downstream on walkable lanes), or
  // lie within k rows of a lane end (entered from a neighbour).
  const double vmax = cfg.speed_urban_mps;
  for (std::size_t t = 1; t < bits.size(); ++t) {
    for (const LaneGrid& g : eng.grids()) {
      const int k = static_cast<int>(std::ceil(vmax * 0.1 / g.ds_m)) + 1;
      auto at = [&](std::size_t tt, int r, int c) {
        if (r < 0 || r >= g.rows) return false;
        const std::size_t w = g.word0 + static_cast<std::size_t>(r) * g.words + c / 64;
        return ((bits[tt][w] >> (c % 64)) & 1u) != 0;
      };
      for (int r = 0; r < g.rows; ++r)
        for (int c = 0; c < g.cols; ++c) {
          if (!at(t, r, c) || at(t - 1, r, c)) continue;
          bool source = r < k || (g.both_ways && r >= g.rows - k);
          for (int i = 1; i <= k && !source; ++i) source = at(t - 1, r - i, c) || (g.both_ways && at(t - 1, r + i, c));
          ASSERT_TRUE(source) << "lane " << g.lane << " row " << r << " col " << c << " step " << t;
        }
    }
  }
}

TEST(GridOcclusion, SameResultForAnyThreadCount) {
  UMBRA_REQUIRE_SHARED();
  const std::string f = test::evaluation_scenarios().at(1);
  std::vector<std::vector<std::uint64_t>> b1, b2, b8;
  EngineConfig c1, c2, c8;
  c1.threads = 1;
  c2.threads = 2;
  c8.threads = 8;
  auto r1 = run_scenario(f, c1, 60, &b1);
  auto r2 = run_scenario(f, c2, 60, &b2);
  auto r8 = run_scenario(f, c8, 60, &b8);
  ASSERT_EQ(r1.size(), r2.size());
  ASSERT_EQ(r1.size(), r8.size());
  for (std::size_t i = 0; i < r1.size(); ++i) {
    EXPECT_EQ(r1[i].occluded_area_m2, r2[i].occluded_area_m2);
    EXPECT_EQ(r1[i].occluded_area_m2, r8[i].occluded_area_m2);
    EXPECT_EQ(r1[i].visible_area_m2, r8[i].visible_area_m2);
    EXPECT_EQ(r1[i].visible_obstacles, r8[i].visible_obstacles);
    EXPECT_TRUE(b1[i] == b2[i] && b1[i] == b8[i]) << "step " << i;
  }
}

TEST(GridOcclusion, StepAllocatesNothingInSteadyState) {
  UMBRA_REQUIRE_SHARED();
  test::expect_grid_steps_allocate_nothing(EngineConfig{});
}

TEST(GridOcclusion, UpdateEveryKPropagatesOnlyOnUpdateSteps) {
  EngineConfig cfg;
  cfg.update_every = 3;
  cfg.sensor_range_m = 1000;
  Rig rig(test::straight_scenario({{-100, 400, -2, 2, "urban", 0}}, {{0, -19.5, 1, 1}}), cfg);
  rig.step(0, {0, -30});
  double last = rig.occluded_extent(0).second;
  for (int n = 1; n <= 12; ++n) {
    rig.step(n, {0, -5000}, false);
    const double hi = rig.occluded_extent(0).second;
    if (n % 3 == 0) {
      EXPECT_NEAR(hi - last, 3 * 0.1 * cfg.speed_urban_mps, 0.26);
    } else {
      EXPECT_EQ(hi, last);
    }
    last = hi;
  }
}

TEST(GridOcclusion, TrackingOffIsMemoryless) {
  UMBRA_REQUIRE_SHARED();
  EngineConfig cfg;
  cfg.tracking = false;
  for (const StepResult& r : run_scenario(test::tjunction(), cfg, 50))
    EXPECT_DOUBLE_EQ(r.occluded_area_m2, r.memoryless_occluded_area_m2);
}

TEST(GridOcclusion, BudgetExceededIsAClearError) {
  EngineConfig cfg;
  cfg.max_cells = 1000;
  Scenario sc = read_commonroad_string(test::straight_scenario({{0, 100, -2, 2, "urban", 0}}), "big.xml");
  RoadNetwork net(sc);
  try {
    GridOcclusion eng(net, cfg, 0.1, "big.xml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("max_cells"), std::string::npos);
  }
}

TEST(GridOcclusion, OctoMapWallOccludes) {
  // A wall of voxels at sensor height across the lane at x = 20.
  octomap::OcTree tree(0.2);
  for (double y = -3; y <= 3; y += 0.1)
    for (double z = 1.0; z <= 2.0; z += 0.1)
      tree.updateNode(octomap::point3d(20.f, static_cast<float>(y), static_cast<float>(z)), true);
  tree.updateInnerOccupancy();
  const std::string path = (std::filesystem::temp_directory_path() / "umbra_wall.bt").string();
  ASSERT_TRUE(tree.writeBinary(path));
  auto segs = octomap_segments(path, 1.5, 1.0);
  ASSERT_FALSE(segs.empty());
  EngineConfig cfg;
  Rig with(test::straight_scenario({{-10, 100, -2, 2, "urban", 0}}), cfg),
      without(test::straight_scenario({{-10, 100, -2, 2, "urban", 0}}), cfg);
  with.eng->set_static_segments(segs);
  StepResult a = with.step(0, {0, 0}), b = without.step(0, {0, 0});
  EXPECT_NEAR(a.visible_area_m2, 30 * 4, 0.03 * 120);  // x in [-10, 20)
  EXPECT_GT(b.visible_area_m2, 250);
  // A wall below the height band does not occlude.
  EXPECT_TRUE(octomap_segments(path, 10.0, 1.0).empty());
  EXPECT_THROW(octomap_segments("/nonexistent.bt", 1.5, 1.0), InputError);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace umbra

namespace umbra {
namespace {

TEST(GridOcclusion, LateralSpreadWidensASeedAcrossTheLane) {
  EngineConfig narrow = along_s_config(), wide = along_s_config();
  narrow.sensor_range_m = wide.sensor_range_m = 1000;
  wide.lateral_speed_mps = 1.0;
  // A seed in a few columns: the shadow of a small box in the lane, seen
  // from straight behind it.
  const std::string xml = test::straight_scenario({{-100, 20, -4, 4, "urban", 0}}, {{10, -3, 1, 1}});
  Rig a(xml, narrow), b(xml, wide);
  a.step(0, {0, -3});
  b.step(0, {0, -3});
  for (int n = 1; n <= 10; ++n) {
    a.step(n, {0, -5000}, false);
    b.step(n, {0, -5000}, false);
  }
  StepResult ra = a.step(11, {0, -5000}, false), rb = b.step(11, {0, -5000}, false);
  EXPECT_GT(rb.occluded_area_all_m2, 1.5 * ra.occluded_area_all_m2);
  // Lateral spread cannot leave the lane: at most the whole lane width.
  const LaneGrid& g = b.eng->grids()[0];
  int cols_a = 0, cols_b = 0;
  for (int c = 0; c < g.cols; ++c) {
    bool ia = false, ib = false;
    for (int r = 0; r < g.rows; ++r) {
      ia |= a.eng->occluded(g, r, c);
      ib |= b.eng->occluded(g, r, c);
    }
    cols_a += ia;
    cols_b += ib;
  }
  EXPECT_LT(cols_a, g.cols / 2);  // without spread the seed keeps its columns
  // ceil(1 m/s * 0.1 s / 0.25 m) = 1 column per update, 11 updates; the seed
  // touches the right bound, so it can only spread to the left.
  EXPECT_EQ(cols_b, std::min(g.cols, cols_a + 11));
}

TEST(GridOcclusion, SpeedFromLimitUsesTheLaneletsLimit) {
  EngineConfig cfg = along_s_config();
  cfg.sensor_range_m = 1000;
  cfg.speed_from_limit = true;
  std::string xml = test::straight_scenario({{-100, 400, -2, 2, "urban", 0}}, {{0, -19.5, 1, 1}});
  // A 2018b-style speed limit of 30 m/s on the lanelet.
  xml.replace(xml.find("<laneletType>"), 0, "<speedLimit>30</speedLimit>");
  Rig rig(xml, cfg);
  rig.step(0, {0, -30});
  const double h0 = rig.occluded_extent(0).second;
  for (int n = 1; n <= 10; ++n) rig.step(n, {0, -5000}, false);
  EXPECT_NEAR(rig.occluded_extent(0).second - h0, 10 * 0.1 * 30, 0.26);
}

}  // namespace
}  // namespace umbra
