// The polygon variant: closed forms, shadows of circles and polygons against
// ray casting, order independence, determinism, tracking semantics, and
// agreement with the grid variant on shipped scenarios.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include <gtest/gtest.h>

#include "test_util.hpp"
#include "umbra/commonroad.hpp"
#include "umbra/error.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/polygon_occlusion.hpp"
#include "umbra/replay.hpp"
#include "umbra/route.hpp"

namespace umbra {
namespace {

struct PolyRig {
  Scenario sc;
  std::unique_ptr<RoadNetwork> net;
  std::unique_ptr<PolygonOcclusion> eng;
  Outlines occ, targets;
  PolyRig(const Scenario& s, const EngineConfig& cfg) : sc(s) {
    net = std::make_unique<RoadNetwork>(sc);
    eng = std::make_unique<PolygonOcclusion>(*net, cfg, sc.dt_s);
    eng->set_obstacle_capacity(sc.obstacles.size());
  }
  PolyRig(const std::string& xml, const EngineConfig& cfg) : PolyRig(read_commonroad_string(xml, "test.xml"), cfg) {}
  StepResult step(int t, Vec2 ego, bool with_obstacles = true) {
    if (with_obstacles) scenario_occluders(sc, t, eng->origin(), false, occ, targets);
    else {
      occ.clear();
      targets.clear();
    }
    return eng->step(t, EgoState{ego, 0.0, 0.0}, occ, targets);
  }
  // x extent of the tracked occluded area (world frame).
  std::pair<double, double> occluded_x() const {
    double lo = 1e18, hi = -1e18;
    for (const auto& r : eng->occluded_rings())
      for (const Vec2& p : r) {
        lo = std::min(lo, p.x());
        hi = std::max(hi, p.x());
      }
    return {lo, hi};
  }
};

// Same lane, box and ego as GridOcclusion.StraightLaneBoxOccluderMatchesClosedForm.
TEST(PolygonOcclusion, StraightLaneBoxOccluderMatchesClosedForm) {
  EngineConfig cfg;
  PolyRig rig(test::straight_scenario({{-10, 100, -2, 2, "urban", 0}}, {{21, 1.5, 2, 2}}), cfg);
  StepResult r = rig.step(0, {0, 0});
  const double R = cfg.sensor_range_m;
  double in_range = 0, hidden = 0;
  const double dx = 1e-4;
  for (double x = -10 + dx / 2; x < 100; x += dx) {
    if (std::abs(x) >= R) continue;
    const double ymax = std::sqrt(R * R - x * x);
    const double y0 = std::max(-2.0, -ymax), y1 = std::min(2.0, ymax);
    if (y1 <= y0) continue;
    in_range += (y1 - y0) * dx;
    double h0 = 1, h1 = 0;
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
  // Exact polygons: only the disc's inscribed 256-gon differs (its radius
  // falls short by R(1 - cos(pi/256)) = 4.5 mm), so 0.1% is ample.
  EXPECT_NEAR(r.visible_area_m2, in_range - hidden, 1e-3 * (in_range - hidden));
  EXPECT_NEAR(r.occluded_area_m2, hidden, 1e-3 * hidden);
  EXPECT_NEAR(r.memoryless_occluded_area_m2, hidden, 1e-3 * hidden);
  EXPECT_EQ(r.visible_obstacles, 1);
  EXPECT_NEAR(rig.eng->road_area_m2(), 110 * 4, 1e-9);
  // The whole lane beyond the range is occluded too.
  EXPECT_NEAR(r.occluded_area_all_m2, 110 * 4 - (in_range - hidden), 1e-3 * 110 * 4);
}

// Ray-cast oracle: a point is hidden when the sight line from e crosses an
// occluder edge or an exact circle, or lies inside one.
bool segments_cross(const Vec2& p, const Vec2& q, const Vec2& a, const Vec2& b) {
  auto cross = [](const Vec2& u, const Vec2& v) { return u.x() * v.y() - u.y() * v.x(); };
  const double d1 = cross(q - p, a - p), d2 = cross(q - p, b - p), d3 = cross(b - a, p - a), d4 = cross(b - a, q - a);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0));
}
bool hidden(const Vec2& e, const Vec2& p, const std::vector<Vec2>& poly, const Vec2& cc, double r) {
  for (std::size_t i = 0; i < poly.size(); ++i)
    if (segments_cross(e, p, poly[i], poly[(i + 1) % poly.size()])) return true;
  const Vec2 d = p - e;
  const double t = std::clamp((cc - e).dot(d) / d.squaredNorm(), 0.0, 1.0);
  return (e + t * d - cc).norm() < r;
}

// A circle and a concave polygon (a U opening away from the sensor, 8
// vertices) on a wide lane: the hidden area against ray casting over a fine
// lattice. Using only the first 4 vertices of the U (as the reference does)
// would be far off, which the test also shows.
TEST(PolygonOcclusion, CircleAndPolygonShadowsMatchRayCasting) {
  EngineConfig cfg;
  cfg.tracking = false;
  PolyRig rig(test::straight_scenario({{-10, 100, -4, 4, "urban", 0}}), cfg);
  const std::vector<Vec2> u = {{35, -3}, {40, -3}, {40, -2}, {36, -2}, {36, 2}, {40, 2}, {40, 3}, {35, 3}};
  const Vec2 cc(20, 1.0);
  const double cr = 1.5;
  for (std::size_t i = 0; i < u.size(); ++i) {
    const Vec2 a = rig.eng->to_local(u[i]), b = rig.eng->to_local(u[(i + 1) % u.size()]);
    rig.occ.segments.push_back({float(a.x()), float(a.y()), float(b.x()), float(b.y()), 0});
  }
  const Vec2 c = rig.eng->to_local(cc);
  rig.occ.circles.push_back({float(c.x()), float(c.y()), float(cr), 1});
  rig.eng->set_obstacle_capacity(2);
  const Vec2 e(0, 0);
  StepResult r = rig.eng->step(0, EgoState{e, 0, 0}, rig.occ, rig.occ);
  const std::vector<Vec2> first4(u.begin(), u.begin() + 4);
  double hid = 0, hid4 = 0;
  const double h = 0.01;
  for (double x = 15 + h / 2; x < 60; x += h)
    for (double y = -4 + h / 2; y < 4; y += h) {
      const Vec2 p(x, y);
      if (p.norm() >= cfg.sensor_range_m) continue;
      hid += hidden(e, p, u, cc, cr) ? h * h : 0;
      hid4 += hidden(e, p, first4, cc, cr) ? h * h : 0;
    }
  // Lattice error ~ h * boundary length / 2 at worst, far less on average;
  // the 64-gon circle's shadow is narrower by cos(pi/64) (0.12%).
  EXPECT_NEAR(r.memoryless_occluded_area_m2, hid, 5e-3 * hid);
  EXPECT_GT(std::abs(hid4 - hid), 0.1 * hid);
  EXPECT_EQ(r.visible_obstacles, 2);
}

// The bundled scenario with its occluders shuffled and edges reversed gives
// bit-identical results: the result depends on the set of edges only.
TEST(PolygonOcclusion, ResultDoesNotDependOnOccluderOrder) {
  Scenario sc = read_commonroad_file(test::default_scenario());
  RoadNetwork net(sc);
  EngineConfig cfg;
  PolygonOcclusion a(net, cfg, sc.dt_s), b(net, cfg, sc.dt_s);
  a.set_obstacle_capacity(sc.obstacles.size());
  b.set_obstacle_capacity(sc.obstacles.size());
  Route route = plan_route(net, sc.planning_problems.at(0));
  std::mt19937 rng(7);
  Outlines occ, targets, shuffled;
  for (int t = 0; t < 12; ++t) {
    scenario_occluders(sc, t, a.origin(), false, occ, targets);
    const std::size_t ns = occ.segments.size(), nc = occ.circles.size();
    std::vector<std::size_t> ps(ns), pc(nc);
    std::iota(ps.begin(), ps.end(), 0);
    std::iota(pc.begin(), pc.end(), 0);
    std::shuffle(ps.begin(), ps.end(), rng);
    std::shuffle(pc.begin(), pc.end(), rng);
    shuffled.clear();
    for (std::size_t k : ps) {
      const Segment& g = occ.segments[k];
      if (k % 2) shuffled.segments.push_back({g.bx, g.by, g.ax, g.ay, g.owner});
      else shuffled.segments.push_back(g);
    }
    for (std::size_t k : pc) {
      shuffled.circles.push_back(occ.circles[k]);
    }
    const double s = 5.0 * t * sc.dt_s;
    const EgoState e{route.reference.point(s), route.reference.heading(s), 5.0};
    const StepResult ra = a.step(t, e, occ, targets), rb = b.step(t, e, shuffled, targets);
    EXPECT_EQ(ra.visible_area_m2, rb.visible_area_m2) << t;
    EXPECT_EQ(ra.occluded_area_m2, rb.occluded_area_m2) << t;
    EXPECT_EQ(ra.occluded_area_all_m2, rb.occluded_area_all_m2) << t;
    EXPECT_EQ(ra.memoryless_occluded_area_m2, rb.memoryless_occluded_area_m2) << t;
    EXPECT_EQ(ra.visible_obstacles, rb.visible_obstacles) << t;
    EXPECT_EQ(a.visible_obstacle(), b.visible_obstacle()) << t;
  }
}

// Replays a scenario along its route with both variants (same occluders).
void replay(const std::string& file, const EngineConfig& cfg, int steps, std::vector<StepResult>* grid,
            std::vector<StepResult>* poly) {
  Scenario sc = read_commonroad_file(file);
  RoadNetwork net(sc);
  std::unique_ptr<GridOcclusion> g;
  if (grid) {
    g = std::make_unique<GridOcclusion>(net, cfg, sc.dt_s);
    g->set_obstacle_capacity(sc.obstacles.size());
  }
  PolygonOcclusion p(net, cfg, sc.dt_s, file);
  p.set_obstacle_capacity(sc.obstacles.size());
  const PlanningProblem& pp = sc.planning_problems.at(0);
  Route route = plan_route(net, pp, file);
  auto s0 = route.reference.project(*pp.initial_state.position);
  const double v = std::max(1.0, pp.initial_state.velocity_mps->mid());
  Outlines occ, targets;
  for (int t = 0; t < steps; ++t) {
    const double s = s0->s + v * sc.dt_s * t;
    if (s > route.reference.length()) break;
    const EgoState e{route.reference.point(s), route.reference.heading(s), v};
    scenario_occluders(sc, t, p.origin(), false, occ, targets);
    if (poly) poly->push_back(p.step(t, e, occ, targets));
    if (grid) grid->push_back(g->step(t, e, occ, targets));
  }
}

TEST(PolygonOcclusion, SameResultsOnEveryRun) {
  UMBRA_REQUIRE_SHARED();
  std::vector<StepResult> a, b;
  replay(test::tjunction(), EngineConfig{}, 15, nullptr, &a);
  replay(test::tjunction(), EngineConfig{}, 15, nullptr, &b);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].visible_area_m2, b[i].visible_area_m2);
    EXPECT_EQ(a[i].occluded_area_m2, b[i].occluded_area_m2);
    EXPECT_EQ(a[i].occluded_area_all_m2, b[i].occluded_area_all_m2);
    EXPECT_EQ(a[i].visible_obstacles, b[i].visible_obstacles);
  }
}

// The tracked set is always a subset of what is not visible now.
TEST(PolygonOcclusion, TrackingNeverAboveMemoryless) {
  UMBRA_REQUIRE_SHARED();
  const auto eval = test::evaluation_scenarios();
  for (const std::string& f : {test::tjunction(), eval.at(0), eval.at(3)}) {
    for (int every : {1, 3}) {
      SCOPED_TRACE(f + " update_every " + std::to_string(every));
      EngineConfig cfg;
      cfg.update_every = every;
      std::vector<StepResult> p;
      replay(f, cfg, 25, nullptr, &p);
      ASSERT_FALSE(p.empty());
      for (const StepResult& r : p)
        EXPECT_LE(r.occluded_area_m2, r.memoryless_occluded_area_m2 * (1 + 1e-9) + 1e-6) << r.step;
    }
  }
}

// Grid (0.25 m) against polygon on the bundled scenario, the paper's
// T-junction and its seven evaluation scenarios: visible areas per step and
// summed, and the memoryless occluded area summed (docs/polygon-variant.md
// justifies the tolerances).
TEST(PolygonOcclusion, AgreesWithGridOnShippedScenarios) {
  std::vector<std::string> files = {test::default_scenario()};
  if (std::filesystem::exists(test::tjunction())) {
    files.push_back(test::tjunction());
    for (const std::string& f : test::evaluation_scenarios()) files.push_back(f);
  } else {
    test::note_missing_shared();  // without it only the bundled file is compared
  }
  for (const std::string& f : files) {
    SCOPED_TRACE(f);
    std::vector<StepResult> g, p;
    replay(f, EngineConfig{}, 20, &g, &p);
    ASSERT_EQ(g.size(), p.size());
    ASSERT_FALSE(g.empty());
    double gv = 0, pv = 0, gm = 0, pm = 0;
    for (std::size_t i = 0; i < g.size(); ++i) {
      EXPECT_NEAR(g[i].visible_area_m2, p[i].visible_area_m2, 0.01 * p[i].visible_area_m2) << i;
      gv += g[i].visible_area_m2;
      pv += p[i].visible_area_m2;
      gm += g[i].memoryless_occluded_area_m2;
      pm += p[i].memoryless_occluded_area_m2;
    }
    EXPECT_NEAR(gv, pv, 0.005 * pv);
    EXPECT_NEAR(gm, pm, 0.05 * pm + 0.005 * pv);
  }
}

// A seed from a small box's shadow, then nothing seen: the front moves by
// v*dt per update (never ahead; behind by at most the buffer's chord sag per
// update), a road lane never grows backward, a sidewalk grows both ways.
TEST(PolygonOcclusion, FrontsMoveByVdtDownstreamOnly) {
  EngineConfig cfg;
  cfg.sensor_range_m = 1000;
  cfg.inflow = false;  // the map's edge would grow in from x = -100
  PolyRig road(test::straight_scenario({{-100, 400, -2, 2, "urban", 0}}, {{0, -19.5, 1, 1}}), cfg);
  PolyRig walk(test::straight_scenario({{-100, 400, -2, 2, "sidewalk", 0}}, {{0, -19.5, 1, 1}}), cfg);
  road.step(0, {0, -30});
  walk.step(0, {0, -30});
  const auto [lo0, hi0] = road.occluded_x();
  const auto [wlo0, whi0] = walk.occluded_x();
  ASSERT_LT(hi0 - lo0, 5.0);
  const double sag = 1 - std::cos(M_PI / (4 * cfg.polygon_buffer_quadrant_segments));
  for (int n = 1; n <= 30; ++n) {
    road.step(n, {0, -5000}, false);
    walk.step(n, {0, -5000}, false);
    const auto [lo, hi] = road.occluded_x();
    const double r = cfg.speed_urban_mps * 0.1;
    EXPECT_LE(hi, hi0 + n * r + 1e-6) << n;
    EXPECT_GE(hi, hi0 + n * r * (1 - sag) - 1e-6) << n;
    EXPECT_GE(lo, lo0 - 1e-6) << n;
    const auto [wlo, whi] = walk.occluded_x();
    const double w = cfg.speed_sidewalk_mps * 0.1;
    EXPECT_NEAR(whi, whi0 + n * w, n * w * sag + 1e-6) << n;
    EXPECT_NEAR(wlo, wlo0 - n * w, n * w * sag + 1e-6) << n;
  }
}

// Pieces at most polygon_min_area_m2 are dropped and an empty chain starts
// again from chain − visible: with a huge minimum every update re-initialises,
// so the tracked area equals the memoryless one.
TEST(PolygonOcclusion, DroppedPiecesReinitialiseFromNotVisible) {
  EngineConfig cfg;
  cfg.polygon_min_area_m2 = 1e12;
  PolyRig rig(
      test::straight_scenario({{-10, 100, -2, 2, "urban", 2}, {100, 150, -2, 2, "urban", 0}}, {{21, 1.5, 2, 2}}), cfg);
  for (int t = 0; t < 5; ++t) {
    StepResult r = rig.step(t, {2.0 * t, 0});
    EXPECT_NEAR(r.occluded_area_m2, r.memoryless_occluded_area_m2, 1e-6 * r.memoryless_occluded_area_m2) << t;
  }
}

// Inflow and re-initialisation switches, as the grid's: a lane seen empty
// whole at step 0, then seen only far from its start: inflow grows in from
// the start by v*dt per update; with reinit "none" an emptied chain stays
// empty, with "lanelet" (per chain) and "global" it starts again.
TEST(PolygonOcclusion, InflowAndReinitSwitches) {
  double area[2] = {0, 0};
  for (bool inflow : {true, false}) {
    EngineConfig cfg;
    cfg.sensor_range_m = 30;
    cfg.inflow = inflow;
    cfg.reinit = "none";
    PolyRig rig(test::straight_scenario({{0, 100, -2, 2, "urban", 0}}), cfg);
    rig.step(0, {10, 0});
    for (int n = 1; n <= 5; ++n) rig.step(n, {80, 0});  // sees x in [50, 100]
    area[inflow ? 1 : 0] = rig.step(6, {80, 0}).occluded_area_all_m2;
  }
  // 6 updates of 0.56 m in from the start, across the 4 m lane.
  EXPECT_NEAR(area[1] - area[0], 6 * 20.0 / 3.6 * 0.1 * 4, 0.3);
  for (std::string mode : {"none", "lanelet", "global"}) {
    EngineConfig cfg;
    cfg.sensor_range_m = 1000;
    cfg.inflow = false;
    cfg.reinit = mode;
    PolyRig rig(test::straight_scenario({{0, 50, -2, 2, "urban", 0}}), cfg);
    rig.step(0, {10, 0});
    const StepResult r = rig.step(1, {0, -5000}, false);
    EXPECT_EQ(r.occluded_area_all_m2 > 100, mode != "none") << mode;
  }
}

TEST(PolygonOcclusion, LaneChainsCoverEveryLaneletAlongSuccessors) {
  Scenario sc = read_commonroad_file(test::default_scenario());
  RoadNetwork net(sc);
  const auto chains = lane_chains(net, 500.0, 1000);
  std::vector<int> seen(net.size(), 0);
  for (const LaneChain& c : chains) {
    ASSERT_FALSE(c.lanes.empty());
    for (std::size_t k = 0; k < c.lanes.size(); ++k) {
      seen[static_cast<std::size_t>(c.lanes[k])] = 1;
      if (k > 0) {
        const auto& succ = net.lane(c.lanes[k - 1]).successors;
        EXPECT_NE(std::find(succ.begin(), succ.end(), c.lanes[k]), succ.end());
        EXPECT_NEAR(c.s0_m[k], c.s0_m[k - 1] + net.lane(c.lanes[k - 1]).length(), 1e-9);
      }
    }
  }
  for (std::size_t i = 0; i < seen.size(); ++i) EXPECT_TRUE(seen[i]) << "lanelet index " << i;
  EXPECT_THROW(lane_chains(net, 500.0, 1), InputError);
}

}  // namespace
}  // namespace umbra
