// Small planar geometry helpers shared by the engine.
#pragma once

#include <vector>

#include "umbra/scenario.hpp"

namespace umbra {

// Even-odd point-in-polygon test; the polygon may be open or closed.
bool point_in_polygon(const std::vector<Vec2>& poly, const Vec2& p);
// Signed area (CCW positive) of a simple polygon.
double signed_area(const std::vector<Vec2>& poly);
// Vertices of a shape primitive in world frame (rectangles: 4 corners CCW;
// polygons: as given; circles: not applicable, returns the centre only).
std::vector<Vec2> primitive_outline(const ShapePrimitive& p);
double wrap_angle(double a);  // to (-pi, pi]
// Whether two rectangles (centre, heading, length, width) overlap: separating
// axes, O(1).
bool boxes_overlap(const Vec2& c1, double h1, double l1, double w1, const Vec2& c2, double h2, double l2, double w2);

}  // namespace umbra
