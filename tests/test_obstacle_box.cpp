// Obstacle boxes with CommonRoad shape offsets (tests/data/shape_offsets.xml):
// scenario_observations() (obstacle_box()) against the CommonRoad rule
// computed here by hand, centre = position + R(theta) * offset and, for a
// rectangle, heading = theta + the shape's orientation; and the occluder
// outlines of scenario_occluders() against the same boxes, so the safety
// module and the occlusion model see an obstacle in one place.
// tests/python/test_shape_offsets.py checks the Python module against the
// same numbers.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "umbra/commonroad.hpp"
#include "umbra/geometry.hpp"
#include "umbra/replay.hpp"

namespace umbra {
namespace {

constexpr double kExact = 1e-9;  // boxes: double arithmetic
constexpr double kFloat = 1e-4;  // outlines: float coordinates

Scenario shape_offsets() {
  return read_commonroad_file(std::string(UMBRA_SOURCE_DIR) + "/tests/data/shape_offsets.xml");
}

// position + R(theta) * offset.
Vec2 offset_by(const Vec2& position, double theta, const Vec2& offset) {
  return position + Vec2(std::cos(theta) * offset.x() - std::sin(theta) * offset.y(),
                         std::sin(theta) * offset.x() + std::cos(theta) * offset.y());
}

struct Expected {
  Vec2 centre;
  double heading, length, width;
};

// The values the file's comment describes, at step 2 (every obstacle present).
// Obstacle 0: rectangle 4.4 x 1.9, offset (1.2, -0.4), shape orientation 0.3,
// at (20, -1.75), theta 0.25: centre (21.26166..., -1.84068...), heading 0.55.
Expected rectangle() { return {offset_by(Vec2(20, -1.75), 0.25, Vec2(1.2, -0.4)), 0.25 + 0.3, 4.4, 1.9}; }
// Obstacle 1: circle of radius 0.35, offset (0.5, 0.2), at (29.8, 2.2), theta 2.2:
// centre (29.34405..., 2.48655...), heading 2.2, a 0.7 x 0.7 square.
Expected circle() { return {offset_by(Vec2(29.8, 2.2), 2.2, Vec2(0.5, 0.2)), 2.2, 0.7, 0.7}; }
// Obstacle 2: polygon (1, 0) (3, 0.5) (2.5, 2) (0.5, 1.5), bounding box
// [0.5, 3] x [0, 2] in its frame (offset (1.75, 1), 2.5 x 2), at (40.6, 0.95),
// theta -0.65: centre (42.59833..., 0.68701...), heading -0.65.
Expected polygon() { return {offset_by(Vec2(40.6, 0.95), -0.65, Vec2(1.75, 1.0)), -0.65, 2.5, 2.0}; }

void expect_box(const Observation& o, const Expected& e, const char* what) {
  SCOPED_TRACE(what);
  EXPECT_NEAR(o.position.x(), e.centre.x(), kExact);
  EXPECT_NEAR(o.position.y(), e.centre.y(), kExact);
  EXPECT_NEAR(std::remainder(o.orientation_rad - e.heading, 2 * M_PI), 0.0, kExact);
  EXPECT_NEAR(o.length_m, e.length, kExact);
  EXPECT_NEAR(o.width_m, e.width, kExact);
}

// The end points of `owner`'s segments.
std::vector<Vec2> segment_points(const Outlines& o, std::int32_t owner) {
  std::vector<Vec2> out;
  for (const Segment& s : o.segments)
    if (s.owner == owner) {
      out.emplace_back(s.ax, s.ay);
      out.emplace_back(s.bx, s.by);
    }
  return out;
}

bool has_point_near(const std::vector<Vec2>& pts, const Vec2& p) {
  for (const Vec2& q : pts)
    if ((q - p).norm() < kFloat) return true;
  return false;
}

TEST(ObstacleBox, FileReadsAsWritten) {
  const Scenario sc = shape_offsets();
  EXPECT_TRUE(sc.warnings.empty()) << sc.warnings.front();
  ASSERT_EQ(sc.obstacles.size(), 3u);
  EXPECT_EQ(sc.obstacles[0].shape.front().kind, ShapePrimitive::Kind::Rectangle);
  EXPECT_EQ(sc.obstacles[1].shape.front().kind, ShapePrimitive::Kind::Circle);
  EXPECT_EQ(sc.obstacles[2].shape.front().kind, ShapePrimitive::Kind::Polygon);
  EXPECT_EQ(sc.obstacles[2].shape.front().points.size(), 4u);  // closing point dropped
}

TEST(ObstacleBox, ExpectedValuesAreTheDocumentedOnes) {
  // The numbers above (and tests/python/test_shape_offsets.py), to their printed digits.
  EXPECT_NEAR(rectangle().centre.x(), 21.26166, 1e-5);
  EXPECT_NEAR(rectangle().centre.y(), -1.84068, 1e-5);
  EXPECT_NEAR(circle().centre.x(), 29.34405, 1e-5);
  EXPECT_NEAR(circle().centre.y(), 2.48655, 1e-5);
  EXPECT_NEAR(polygon().centre.x(), 42.59833, 1e-5);
  EXPECT_NEAR(polygon().centre.y(), 0.68701, 1e-5);
}

TEST(ObstacleBox, ObservationsApplyShapeOffsets) {
  const Scenario sc = shape_offsets();
  std::vector<Observation> obs;
  scenario_observations(sc, 2, {}, obs);
  ASSERT_EQ(obs.size(), 3u);
  expect_box(obs[0], rectangle(), "rectangle");
  expect_box(obs[1], circle(), "circle");
  expect_box(obs[2], polygon(), "polygon");
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(obs[static_cast<std::size_t>(k)].slot, k);
    EXPECT_FALSE(obs[static_cast<std::size_t>(k)].visible);  // no visibility given
  }
  EXPECT_EQ(obs[0].id, 10);
  EXPECT_TRUE(obs[0].is_static);
  EXPECT_EQ(obs[1].type, AgentType::Pedestrian);
  EXPECT_DOUBLE_EQ(obs[1].velocity_mps, 1.3);
  EXPECT_FALSE(obs[2].is_static);
  EXPECT_DOUBLE_EQ(obs[2].velocity_mps, 2.5);
  // The same through obstacle_box() directly.
  const auto pose = sc.obstacles[0].pose_at(2);
  ASSERT_TRUE(pose);
  const auto box = obstacle_box(sc.obstacles[0].shape, pose->position, pose->orientation_rad);
  ASSERT_TRUE(box);
  EXPECT_NEAR((box->centre - rectangle().centre).norm(), 0.0, kExact);
  // After the polygon's trajectory ends (step 3) it has no pose: no box.
  scenario_observations(sc, 3, {}, obs);
  EXPECT_FALSE(sc.obstacles[2].pose_at(3));
  EXPECT_EQ(obs[2].length_m, 0.0);
  EXPECT_GT(obs[1].length_m, 0.0);
}

TEST(ObstacleBox, OutlinesAgreeWithObservations) {
  const Scenario sc = shape_offsets();
  std::vector<Observation> obs;
  scenario_observations(sc, 2, {}, obs);
  Outlines occ, targets;
  reserve_for(sc, occ);
  reserve_for(sc, targets);
  // Origin (0, 0): outlines in world coordinates.
  scenario_occluders(sc, 2, Vec2(0, 0), true, occ, targets);

  // Rectangle: its four segments join the box's corners.
  const Observation& r = obs[0];
  const std::array<Vec2, 4> corners = box_corners(r.position, r.orientation_rad, r.length_m, r.width_m);
  for (const Outlines* o : {&occ, &targets}) {
    const std::vector<Vec2> pts = segment_points(*o, 0);
    ASSERT_EQ(pts.size(), 8u);
    for (const Vec2& c : corners) EXPECT_TRUE(has_point_near(pts, c)) << c.transpose();
    for (const Vec2& p : pts) EXPECT_TRUE(has_point_near({corners.begin(), corners.end()}, p)) << p.transpose();
  }

  // Circle: the occluder circle is centred on the box, its square's half side.
  int circles = 0;
  for (const Circle& c : occ.circles) {
    if (c.owner != 1) continue;
    ++circles;
    EXPECT_NEAR(c.cx, obs[1].position.x(), kFloat);
    EXPECT_NEAR(c.cy, obs[1].position.y(), kFloat);
    EXPECT_NEAR(c.radius_m, obs[1].length_m / 2, kFloat);
  }
  EXPECT_EQ(circles, 1);

  // Polygon: its vertices lie in the box and touch each of its sides.
  const Observation& p = obs[2];
  const std::vector<Vec2> pts = segment_points(occ, 2);
  ASSERT_EQ(pts.size(), 8u);
  const Vec2 along(std::cos(p.orientation_rad), std::sin(p.orientation_rad)), across(-along.y(), along.x());
  double lo_u = 1e9, hi_u = -1e9, lo_v = 1e9, hi_v = -1e9;
  for (const Vec2& q : pts) {
    const double u = (q - p.position).dot(along), v = (q - p.position).dot(across);
    lo_u = std::min(lo_u, u);
    hi_u = std::max(hi_u, u);
    lo_v = std::min(lo_v, v);
    hi_v = std::max(hi_v, v);
  }
  EXPECT_NEAR(lo_u, -p.length_m / 2, kFloat);
  EXPECT_NEAR(hi_u, p.length_m / 2, kFloat);
  EXPECT_NEAR(lo_v, -p.width_m / 2, kFloat);
  EXPECT_NEAR(hi_v, p.width_m / 2, kFloat);
}

}  // namespace
}  // namespace umbra
