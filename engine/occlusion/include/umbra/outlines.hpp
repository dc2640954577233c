// Obstacle outlines at one time step, in an occlusion model's local frame
// (world - OcclusionModel::origin()): the occluders that cast shadows, or the
// targets whose visibility a step reports. Plain vectors; an Outlines with
// enough capacity (reserve) is filled without allocating.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "umbra/scenario.hpp"

namespace umbra {

// Owner: the obstacle an outline belongs to, an index into
// OcclusionModel::visible_obstacle(); -1 occludes and is never reported.
struct Segment {
  float ax = 0, ay = 0, bx = 0, by = 0;  // end points (m, local frame)
  std::int32_t owner = -1;
};
struct Circle {
  float cx = 0, cy = 0, radius_m = 0;  // centre (m, local frame) and radius
  std::int32_t owner = -1;
};

struct Outlines {
  std::vector<Segment> segments;
  std::vector<Circle> circles;
  void clear() {
    segments.clear();
    circles.clear();
  }
  void reserve(std::size_t n_segments, std::size_t n_circles) {
    segments.reserve(n_segments);
    circles.reserve(n_circles);
  }
};

// Local coordinates beyond this (m) are not meaningful in float and would
// overflow squared distances: such outlines, and ego states, are rejected.
inline constexpr double kMaxLocalCoordinateM = 1e9;
// Whether an outline bounds a region: finite coordinates within
// kMaxLocalCoordinateM, and a circle radius > 0. Both models skip the others.
bool usable(const Segment& s);
bool usable(const Circle& c);

// Appended to `o` in the local frame centred on `origin`.
// Allocation-free while `o` has capacity.
void add_box(Outlines& o, const Vec2& origin, const Vec2& centre, double heading_rad, double length_m, double width_m,
             std::int32_t owner);
void add_polygon(Outlines& o, const Vec2& origin, std::span<const Vec2> vertices, std::int32_t owner);
void add_circle(Outlines& o, const Vec2& origin, const Vec2& centre, double radius_m, std::int32_t owner);
// Segments (world) in the local frame centred on `origin`, owner -1.
std::vector<Segment> local_segments(const std::vector<std::array<Vec2, 2>>& segments, const Vec2& origin);

}  // namespace umbra
