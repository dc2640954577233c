#include "umbra/outlines.hpp"

#include <cmath>

#include "umbra/geometry.hpp"

namespace umbra {
namespace {
bool usable(float v) { return std::abs(v) <= static_cast<float>(kMaxLocalCoordinateM); }  // false for NaN

void push_segment(Outlines& o, const Vec2& a, const Vec2& b, std::int32_t owner) {
  o.segments.push_back({static_cast<float>(a.x()), static_cast<float>(a.y()), static_cast<float>(b.x()),
                        static_cast<float>(b.y()), owner});
}
}  // namespace

bool usable(const Segment& s) { return usable(s.ax) && usable(s.ay) && usable(s.bx) && usable(s.by); }
bool usable(const Circle& c) { return usable(c.cx) && usable(c.cy) && c.radius_m > 0 && usable(c.radius_m); }

void add_box(Outlines& o, const Vec2& origin, const Vec2& centre, double heading_rad, double length_m, double width_m,
             std::int32_t owner) {
  const std::array<Vec2, 4> q = box_corners(centre - origin, heading_rad, length_m, width_m);
  for (int k = 0; k < 4; ++k) push_segment(o, q[k], q[(k + 1) % 4], owner);
}

void add_polygon(Outlines& o, const Vec2& origin, std::span<const Vec2> vertices, std::int32_t owner) {
  const std::size_t n = vertices.size();
  if (n < 2) return;
  for (std::size_t k = 0; k < n; ++k) push_segment(o, vertices[k] - origin, vertices[(k + 1) % n] - origin, owner);
}

void add_circle(Outlines& o, const Vec2& origin, const Vec2& centre, double radius_m, std::int32_t owner) {
  const Vec2 c = centre - origin;
  o.circles.push_back({static_cast<float>(c.x()), static_cast<float>(c.y()), static_cast<float>(radius_m), owner});
}

std::vector<Segment> local_segments(const std::vector<std::array<Vec2, 2>>& segments, const Vec2& origin) {
  Outlines o;
  o.segments.reserve(segments.size());
  for (const auto& s : segments) push_segment(o, s[0] - origin, s[1] - origin, -1);
  return std::move(o.segments);
}

}  // namespace umbra
