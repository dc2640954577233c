// A curvilinear (Frenet) frame along a polyline: arc length s and signed
// lateral offset d (positive to the left). Between vertices the frame uses
// mitred vertex normals blended linearly, so offset curves are parallel to each
// segment and both directions of the mapping are closed-form and exact inverses
// of each other (the round trip is limited by floating point only).
//
// Preconditions: at least 2 distinct vertices; no turn sharper than ~150 deg
// between consecutive segments (real lanes are far smoother). Complexity:
// point() O(log n), project() O(n) (use a hint or a spatial index for long
// paths).
#pragma once

#include <optional>
#include <vector>

#include "umbra/scenario.hpp"

namespace umbra {

struct FrenetPoint {
  double s = 0.0;
  double d = 0.0;
};

class CurvilinearFrame {
 public:
  CurvilinearFrame() = default;
  // Throws std::invalid_argument when fewer than 2 distinct vertices remain.
  explicit CurvilinearFrame(std::vector<Vec2> vertices);

  double length() const { return s_.empty() ? 0.0 : s_.back(); }
  const std::vector<Vec2>& vertices() const { return v_; }
  const std::vector<double>& arc_lengths() const { return s_; }

  // World point at (s, d); s outside [0, length] extrapolates the end segments.
  Vec2 point(double s, double d = 0.0) const;
  // The same on segment i = segment_index(arc_lengths(), s), for callers
  // that already looked the segment up.
  Vec2 point_on_segment(std::size_t i, double s, double d) const;
  // Unit tangent and heading (rad) of the centre line at s.
  Vec2 tangent(double s) const;
  double heading(double s) const;
  // (s, d) of a world point; the segment with the smallest |d| among those
  // whose normal band holds the point. Points before the start or past the end
  // project onto the extended end segments (s < 0 or s > length). Absent only
  // when no segment's band holds the point (e.g. beyond a sharp corner's miter).
  std::optional<FrenetPoint> project(const Vec2& p) const;

 private:
  std::size_t segment_at(double s) const;
  std::vector<Vec2> v_;    // vertices
  std::vector<double> s_;  // arc length at each vertex
  std::vector<Vec2> n_;    // mitred normal at each vertex (n . segment normal = 1)
  std::vector<Vec2> t_;    // unit tangent of each segment
};

// Densify a polyline so that no segment is longer than max_step_m (geometry
// unchanged). Removes consecutive duplicate points.
std::vector<Vec2> densify(const std::vector<Vec2>& pts, double max_step_m);
// Resample a polyline to n points equally spaced in arc length.
std::vector<Vec2> resample(const std::vector<Vec2>& pts, std::size_t n);
double polyline_length(const std::vector<Vec2>& pts);
// Index i of the segment [arc[i], arc[i+1]] holding s (clamped to the first
// and last segment); arc ascending with at least 2 entries.
std::size_t segment_index(const std::vector<double>& arc, double s);

}  // namespace umbra
