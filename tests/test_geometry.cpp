// engine/road geometry: BandedPolygon against the brute-force even-odd test
// it accelerates, on random polygons (self-intersecting ones too), on every
// lanelet of the shared scenarios, and at vertices and edges.
#include <random>

#include <gtest/gtest.h>

#include "test_util.hpp"
#include "umbra/commonroad.hpp"
#include "umbra/geometry.hpp"
#include "umbra/road_network.hpp"

namespace umbra {
namespace {

TEST(BandedPolygon, AgreesWithBruteForceOnRandomPolygons) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-10, 10);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<Vec2> poly(3 + trial % 40);
    for (Vec2& v : poly) v = Vec2(u(rng), u(rng));
    const BandedPolygon banded(poly);
    for (int q = 0; q < 500; ++q) {
      // Queries at random, on vertices and on edge midpoints (the boundary).
      Vec2 p(u(rng) * 1.2, u(rng) * 1.2);
      if (q % 5 == 1) p = poly[static_cast<std::size_t>(q) % poly.size()];
      if (q % 5 == 2) p = 0.5 * (poly[static_cast<std::size_t>(q) % poly.size()] + poly[(q + 1) % poly.size()]);
      ASSERT_EQ(banded.contains(p), point_in_polygon(poly, p)) << "trial " << trial << " query " << q;
    }
  }
}

// near_segment's promise, which the grid's overlap aliases rely on (one
// containment test per row where no edge comes near it): when it says no
// edge comes within eps of ab, every point closer than eps to ab has a's
// answer, by the brute-force test. Random polygons, self-intersecting ones
// too, and segments of every length; the test counts both answers so that
// neither side is vacuous. A segment that crosses an edge is always near.
TEST(BandedPolygon, NearSegmentFalseMeansOneAnswerAlongIt) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-10, 10), f(0, 1), side(-1, 1);
  int clear = 0, near = 0;
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<Vec2> poly(3 + trial % 30);
    for (Vec2& v : poly) v = Vec2(u(rng), u(rng));
    const BandedPolygon banded(poly);
    for (int q = 0; q < 50; ++q) {
      const Vec2 a(u(rng) * 1.2, u(rng) * 1.2), b = a + Vec2(u(rng), u(rng)) * (q % 3 == 0 ? 0.05 : 0.5);
      const double eps = q % 2 == 0 ? 1e-4 : 0.3;
      if (banded.near_segment(a, b, eps)) {
        ++near;
        continue;
      }
      ++clear;
      const Vec2 along = b - a, across = along.norm() > 0 ? Vec2(-along.y(), along.x()).normalized() : Vec2(0, 1);
      for (int k = 0; k < 40; ++k) {
        const Vec2 p = a + f(rng) * along + 0.5 * eps * side(rng) * across;
        ASSERT_EQ(point_in_polygon(poly, p), point_in_polygon(poly, a)) << "trial " << trial << " query " << q;
      }
    }
    // From a vertex's neighbourhood straight through it: crosses the boundary.
    const Vec2 v = poly[static_cast<std::size_t>(trial) % poly.size()];
    EXPECT_TRUE(banded.near_segment(v - Vec2(0.1, 0.05), v + Vec2(0.1, 0.05), 1e-6)) << "trial " << trial;
  }
  EXPECT_GT(clear, 1000);
  EXPECT_GT(near, 1000);
}

TEST(BandedPolygon, HorizontalEdgesAndDegenerateCases) {
  const std::vector<Vec2> flat{{0, 0}, {10, 0}, {20, 0}};  // no area
  EXPECT_FALSE(BandedPolygon(flat).contains(Vec2(5, 0)));
  EXPECT_FALSE(BandedPolygon(std::vector<Vec2>{}).contains(Vec2(0, 0)));
  const std::vector<Vec2> rect{{0, 0}, {10, 0}, {10, 2}, {0, 2}};
  const BandedPolygon r(rect);
  EXPECT_TRUE(r.contains(Vec2(5, 1)));
  EXPECT_FALSE(r.contains(Vec2(5, 3)));
  EXPECT_FALSE(r.contains(Vec2(-1, 1)));
  for (double y : {0.0, 2.0, 1.0, -1e-12, 2 + 1e-12})
    for (double x : {0.0, 10.0, 5.0}) EXPECT_EQ(r.contains(Vec2(x, y)), point_in_polygon(rect, Vec2(x, y)));
}

TEST(BandedPolygon, AgreesWithBruteForceOnRealLanelets) {
  UMBRA_REQUIRE_SHARED();
  std::mt19937 rng(3);
  std::size_t lanes = 0;
  for (const std::string& f : test::evaluation_scenarios()) {
    const Scenario sc = read_commonroad_file(f);
    const RoadNetwork net(sc);
    for (const Lane& l : net.lanes()) {
      ++lanes;
      std::uniform_real_distribution<double> ux(l.box.lo.x() - 1, l.box.hi.x() + 1),
          uy(l.box.lo.y() - 1, l.box.hi.y() + 1);
      for (int q = 0; q < 200; ++q) {
        const Vec2 p(ux(rng), uy(rng));
        ASSERT_EQ(l.polygon_index.contains(p), point_in_polygon(l.polygon, p)) << f << " lanelet " << l.id;
      }
      for (const Vec2& v : l.polygon) ASSERT_EQ(l.polygon_index.contains(v), point_in_polygon(l.polygon, v));
    }
  }
  EXPECT_GT(lanes, 100u);
}

}  // namespace
}  // namespace umbra
