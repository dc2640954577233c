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
