// The frame of one lanelet: a ruled surface between its bounds. Points at the
// same fraction of each bound's arc length form rungs; the centre line joins the rung
// midpoints; across the lane, the frame moves along the (linearly blended)
// rung. Unlike a normal-offset frame it stays one-to-one on tight inner
// curves, where the normals of the centre line cross inside the lane.
//
//   s: arc length along the centre line, in [0, length()]
//   d: signed offset along the rung, positive to the left, |d| <= half_width(s)
//
// Both bounds are exactly d = +-half_width(s), so grid columns at fixed fractions
// of the width tile the lanelet polygon without gaps. point() and project()
// are exact inverses (closed form per segment: a quadratic). Complexity:
// point() O(log n); project() O(n) over rungs. Preconditions: the rungs do
// not cross each other (true for any lanelet that is a simple polygon).
#pragma once

#include <limits>
#include <optional>
#include <vector>

#include "umbra/curvilinear_frame.hpp"

namespace umbra {

class LaneFrame {
 public:
  LaneFrame() = default;
  // Both bounds are resampled to a common count by arc length. Throws std::invalid_argument when the centre line has no
  // length.
  LaneFrame(const std::vector<Vec2>& left, const std::vector<Vec2>& right);

  double length() const { return s_.empty() ? 0.0 : s_.back(); }
  Vec2 point(double s, double d = 0.0) const;
  // The rung at s: point(s, d) == centre + d * dir and half_width(s) == half_width_m,
  // computed the same way; one lookup for every d of a row of cells.
  struct Rung {
    Vec2 centre, dir;
    double half_width_m;
    Vec2 at(double d) const { return centre + d * dir; }
  };
  Rung rung(double s) const;
  // hint (optional): in, a segment to try first (any value: only a speed
  // hint, the result is the same); out, the result's segment. Consecutive
  // points along a row give good hints.
  std::optional<FrenetPoint> project(const Vec2& p, std::size_t* hint = nullptr) const;
  // Half the lane width at s (half the rung): the offset of either bound.
  double half_width(double s) const;
  Vec2 tangent(double s) const;
  double heading(double s) const;
  const std::vector<Vec2>& centre() const { return c_; }
  // False when the bounds fold back or cross (seen in real files): then some
  // points have two (s, d) and project() returns the one with smaller |d|.
  bool one_to_one() const { return folded_segments_ == 0; }
  int folded_segments() const { return folded_segments_; }
  const std::vector<double>& arc_lengths() const { return s_; }

 private:
  std::size_t segment_at(double s) const;
  struct Best {
    double t_abs = std::numeric_limits<double>::infinity();
    std::optional<FrenetPoint> point;
    std::size_t segment = 0;
  };
  void project_segment(std::size_t i, const Vec2& p, Best& out) const;
  bool may_reach(std::size_t i, const Vec2& p, double bound) const;
  std::vector<Vec2> c_;    // rung midpoints (centre line vertices)
  std::vector<Vec2> h_;    // half rungs: left point - midpoint
  std::vector<double> s_;  // arc length at each vertex
  int folded_segments_ = 0;
};

}  // namespace umbra
