// Small planar geometry helpers shared by the engine.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "umbra/scenario.hpp"

namespace umbra {

// Even-odd point-in-polygon test; the polygon may be open or closed.
bool point_in_polygon(const std::vector<Vec2>& poly, const Vec2& p);
// The same test in O(k) for the k edges whose y-range meets p's band:
// edges bucketed into horizontal bands of the polygon's y-extent at
// construction (O(n + total band entries) memory). Gives exactly
// point_in_polygon's answer: an edge that can cross p's horizontal ray spans
// p.y, so it is listed in p's band, and each is tested with the same
// arithmetic. Worth it for many queries on one polygon (lanelet outlines).
class BandedPolygon {
 public:
  BandedPolygon() = default;
  explicit BandedPolygon(const std::vector<Vec2>& poly);
  bool contains(const Vec2& p) const;
  // Whether an edge comes within eps of the segment ab (touching counts).
  // False means every point within less than eps of ab is on the same side
  // of the boundary, so contains() gives them all one answer. O(edges in
  // the bands that ab's y-range, widened by eps, meets).
  bool near_segment(const Vec2& a, const Vec2& b, double eps) const;

 private:
  double y0_ = 0, inv_band_ = 0;
  int bands_ = 0;
  std::vector<std::uint32_t> begin_;  // per band, into edges_ (bands_ + 1 entries)
  std::vector<std::array<Vec2, 2>> edges_;
};
// Distance from p to the segment ab (a point when a == b).
double point_segment_distance(const Vec2& p, const Vec2& a, const Vec2& b);
// Signed area (CCW positive) of a simple polygon.
double signed_area(const std::vector<Vec2>& poly);
// Vertices of a shape primitive in world frame (rectangles: 4 corners CCW;
// polygons: as given; circles: not applicable, returns the centre only).
std::vector<Vec2> primitive_outline(const ShapePrimitive& p);
double wrap_angle(double a);
// A rectangle's corners, counter-clockwise from the rear right: centre
// -/+ half the length along the heading, -/+ half the width across. The one
// rectangle of umbra: occluders, obstacle boxes, drawings.
std::array<Vec2, 4> box_corners(const Vec2& centre, double heading_rad, double length_m, double width_m);
// An obstacle as one oriented box (world frame).
struct OrientedBox {
  Vec2 centre{0, 0};
  double heading_rad = 0, length_m = 0, width_m = 0;
};
// The box of an obstacle's shape at a pose. CommonRoad gives an obstacle's
// shape in the obstacle's own frame: a primitive's centre and orientation
// are offsets from the state's position and orientation, so the box's centre
// is position + R(orientation) * centre and a rectangle's heading is
// orientation + its own orientation. The first primitive decides: a
// rectangle is its own box, a circle the square around it (heading of the
// pose), a polygon its axis-aligned bounding box in the obstacle's frame.
// Absent for an empty shape or a polygon without points.
std::optional<OrientedBox> obstacle_box(const Shape& shape, const Vec2& position,
                                        double orientation_rad);  // to (-pi, pi]
// Whether two rectangles (centre, heading, length, width) overlap: separating
// axes, O(1).
bool boxes_overlap(const Vec2& c1, double h1, double l1, double w1, const Vec2& c2, double h2, double l2, double w2);
// The same with each heading given as its unit direction (cos, sin): for
// callers that test one box against many and compute each direction once.
bool boxes_overlap(const Vec2& c1, const Vec2& dir1, double l1, double w1, const Vec2& c2, const Vec2& dir2, double l2,
                   double w2);

}  // namespace umbra
