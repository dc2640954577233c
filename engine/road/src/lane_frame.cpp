#include "umbra/lane_frame.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace umbra {
namespace {
double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }
// Consecutive rungs whose midpoints are closer than this are merged.
constexpr double kMergeDistanceM = 1e-6;
// Rungs are at most this far apart along the longer bound.
constexpr double kRungSpacingM = 0.5;
// Points farther outside than this many widths are not in the frame's domain.
constexpr double kMaxWidths = 50.0;
// may_reach's slack on its box: relative to the bound, and in metres (the
// candidates' roundings are some 1e-12 of the coordinates).
constexpr double kReachSlack = 1e-9, kReachSlackM = 1e-6;
}  // namespace

LaneFrame::LaneFrame(const std::vector<Vec2>& left_in, const std::vector<Vec2>& right_in) {
  // Rungs join points at the same fraction of each bound's length. Files
  // match bound points by index, but on turns the indices often do not
  // correspond (rungs 20 m long, or crossing); equal arc-length fractions keep
  // rungs short and ordered. Straight, well-matched lanelets are unchanged.
  const double len = std::max(polyline_length(left_in), polyline_length(right_in));
  const std::size_t n =
      std::max({left_in.size(), right_in.size(), static_cast<std::size_t>(std::ceil(len / kRungSpacingM)) + 1});
  std::vector<Vec2> left = resample(left_in, n), right = resample(right_in, n);
  for (std::size_t i = 0; i < left.size(); ++i) {
    const Vec2 c = 0.5 * (left[i] + right[i]);
    if (!c_.empty() && (c - c_.back()).norm() < kMergeDistanceM) continue;
    c_.push_back(c);
    h_.push_back(0.5 * (left[i] - right[i]));
  }
  if (c_.size() < 2) throw std::invalid_argument("lanelet centre line has no length");
  s_.assign(c_.size(), 0.0);
  for (std::size_t i = 1; i < c_.size(); ++i) s_[i] = s_[i - 1] + (c_[i] - c_[i - 1]).norm();
  // The Jacobian determinant of the bilinear patch is bilinear in (lam, t):
  // positive at the four corners means one-to-one over the whole patch.
  for (std::size_t i = 0; i + 1 < c_.size(); ++i) {
    const Vec2 e = c_[i + 1] - c_[i], g = h_[i + 1] - h_[i];
    bool ok = true;
    for (double t : {-1.0, 1.0})
      for (double lam : {0.0, 1.0}) ok &= cross(e + t * g, h_[i] + lam * g) > 0;
    folded_segments_ += ok ? 0 : 1;
  }
}

std::size_t LaneFrame::segment_at(double s) const { return segment_index(s_, s); }

LaneFrame::Rung LaneFrame::rung(double s) const {
  const std::size_t i = segment_at(s);
  const double lam = (s - s_[i]) / (s_[i + 1] - s_[i]);
  const double lc = std::clamp(lam, 0.0, 1.0);  // rungs stay fixed past the ends
  const Vec2 h = (1.0 - lc) * h_[i] + lc * h_[i + 1];
  const double w = h.norm();
  const Vec2 dir =
      w > 0 ? Vec2(h / w) : Vec2(-(c_[i + 1] - c_[i]).normalized().y(), (c_[i + 1] - c_[i]).normalized().x());
  return {Vec2(c_[i] + lam * (c_[i + 1] - c_[i])), dir, w};
}

Vec2 LaneFrame::point(double s, double d) const { return rung(s).at(d); }

double LaneFrame::half_width(double s) const {
  const std::size_t i = segment_at(s);
  const double lam = std::clamp((s - s_[i]) / (s_[i + 1] - s_[i]), 0.0, 1.0);
  return ((1.0 - lam) * h_[i] + lam * h_[i + 1]).norm();
}

Vec2 LaneFrame::tangent(double s) const {
  const std::size_t i = segment_at(s);
  return (c_[i + 1] - c_[i]).normalized();
}
double LaneFrame::heading(double s) const {
  const Vec2 t = tangent(s);
  return std::atan2(t.y(), t.x());
}

// Segment i's candidates for p (the roots of its quadratic, the ends'
// extension on the first and last segment): each with a smaller |t| than
// best_t becomes the best.
void LaneFrame::project_segment(std::size_t i, const Vec2& p, Best& out) const {
  const std::size_t nseg = c_.size() - 1;
  const Vec2 e = c_[i + 1] - c_[i], g = h_[i + 1] - h_[i], q = p - c_[i];
  const double L = s_[i + 1] - s_[i];
  // p = c_i + lam e + t (h_i + lam g): eliminating t gives a quadratic.
  const double A = -cross(e, g), B = cross(q, g) - cross(e, h_[i]), C = cross(q, h_[i]);
  double roots[2];
  int nr = 0;
  if (std::abs(A) < 1e-12 * (std::abs(B) + std::abs(C) + 1e-300)) {
    if (B != 0) roots[nr++] = -C / B;
  } else {
    const double disc = B * B - 4 * A * C;
    if (disc < 0) return;
    const double sq = std::sqrt(disc);
    const double r = -0.5 * (B + std::copysign(sq, B));  // stable form
    roots[nr++] = r / A;
    if (r != 0) roots[nr++] = C / r;
  }
  auto take = [&](double t_abs, double s, double d) {
    if (t_abs < out.t_abs) out = {t_abs, FrenetPoint{s, d}, i};
  };
  for (int k = 0; k < nr; ++k) {
    double lam = roots[k];
    const bool first = i == 0, last = i + 1 == nseg;
    constexpr double eps = 1e-9;
    if (lam < -eps && !first) continue;
    if (lam > 1 + eps && !last) continue;
    if (lam < 0 || lam > 1) {
      // Beyond an end the rung is fixed: move along the end segment.
      const Vec2 h = h_[lam < 0 ? i : i + 1];
      const double den = cross(e, h);
      if (den == 0) continue;
      lam = cross(p - c_[i], h) / den;
      if ((lam < 0 && !first) || (lam > 1 && !last)) continue;
      const double t = (p - c_[i] - lam * e).dot(h) / h.squaredNorm();
      take(std::abs(t), s_[i] + lam * L, t * h.norm());
      continue;
    }
    lam = std::clamp(lam, 0.0, 1.0);
    const Vec2 h = h_[i] + lam * g;
    const double hh = h.squaredNorm();
    if (hh == 0) continue;
    const double t = (q - lam * e).dot(h) / hh;
    if (std::abs(t) > kMaxWidths) continue;
    take(std::abs(t), s_[i] + lam * L, t * std::sqrt(hh));
  }
}

// Whether an inner segment i can have a candidate for p with |t| <= bound:
// its candidates lie within the box of c_i, c_i+1 widened by bound times
// the larger of h_i, h_i+1 per axis (plus rounding slack).
bool LaneFrame::may_reach(std::size_t i, const Vec2& p, double bound) const {
  if (!(bound < std::numeric_limits<double>::infinity())) return true;
  const double w = bound * (1.0 + kReachSlack);  // |t| is in half rungs: scaled by h below, metres after
  const double wx = w * std::max(std::abs(h_[i].x()), std::abs(h_[i + 1].x())),
               wy = w * std::max(std::abs(h_[i].y()), std::abs(h_[i + 1].y()));
  return p.x() >= std::min(c_[i].x(), c_[i + 1].x()) - wx - kReachSlackM &&
         p.x() <= std::max(c_[i].x(), c_[i + 1].x()) + wx + kReachSlackM &&
         p.y() >= std::min(c_[i].y(), c_[i + 1].y()) - wy - kReachSlackM &&
         p.y() <= std::max(c_[i].y(), c_[i + 1].y()) + wy + kReachSlackM;
}

// Method: every segment in order, the first smallest |t| wins; inner
// segments that cannot come as close as the best so far (or the hint
// segment's candidate, evaluated first) are skipped, which cannot change
// the winner: every segment with a candidate at or below that bound is
// evaluated, in order.
std::optional<FrenetPoint> LaneFrame::project(const Vec2& p, std::size_t* hint) const {
  const std::size_t nseg = c_.size() - 1;
  double bound = std::numeric_limits<double>::infinity();
  if (hint != nullptr && *hint < nseg) {
    Best probe;
    project_segment(*hint, p, probe);
    bound = probe.t_abs;
  }
  Best best;
  for (std::size_t i = 0; i < nseg; ++i) {
    if (i != 0 && i + 1 != nseg && !may_reach(i, p, std::min(bound, best.t_abs))) continue;
    project_segment(i, p, best);
  }
  if (!best.point) return std::nullopt;
  if (hint != nullptr) *hint = best.segment;
  return best.point;
}

}  // namespace umbra
