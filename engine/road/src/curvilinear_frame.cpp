#include "umbra/curvilinear_frame.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace umbra {
namespace {
Vec2 left_normal(const Vec2& t) { return {-t.y(), t.x()}; }
// Distinct points closer than this are merged: they carry no direction.
constexpr double kMergeDistanceM = 1e-6;
// Miter normals longer than this (a turn of ~150 deg) are capped; the frame is
// then only approximately inverse there.
constexpr double kMaxMiterScale = 4.0;
}  // namespace

double polyline_length(const std::vector<Vec2>& pts) {
  double L = 0;
  for (std::size_t i = 1; i < pts.size(); ++i) L += (pts[i] - pts[i - 1]).norm();
  return L;
}

std::vector<Vec2> densify(const std::vector<Vec2>& pts, double max_step_m) {
  std::vector<Vec2> out;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (!out.empty()) {
      const Vec2 a = out.back(), b = pts[i];
      const double L = (b - a).norm();
      if (L < kMergeDistanceM) continue;
      const int n = static_cast<int>(std::ceil(L / max_step_m));
      for (int k = 1; k < n; ++k) out.push_back(a + (b - a) * (static_cast<double>(k) / n));
    }
    out.push_back(pts[i]);
  }
  return out;
}

std::vector<Vec2> resample(const std::vector<Vec2>& pts, std::size_t n) {
  std::vector<Vec2> out;
  if (pts.empty() || n == 0) return out;
  std::vector<double> s(pts.size(), 0.0);
  for (std::size_t i = 1; i < pts.size(); ++i) s[i] = s[i - 1] + (pts[i] - pts[i - 1]).norm();
  const double L = s.back();
  std::size_t j = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double target = n == 1 ? 0.0 : L * static_cast<double>(k) / static_cast<double>(n - 1);
    while (j + 2 < pts.size() && s[j + 1] < target) ++j;
    if (j + 1 >= pts.size()) {
      out.push_back(pts.back());
      continue;
    }
    const double seg = s[j + 1] - s[j];
    const double w = seg > 0 ? std::clamp((target - s[j]) / seg, 0.0, 1.0) : 0.0;
    out.push_back(pts[j] + w * (pts[j + 1] - pts[j]));
  }
  return out;
}

CurvilinearFrame::CurvilinearFrame(std::vector<Vec2> vertices) {
  for (const Vec2& p : vertices)
    if (v_.empty() || (p - v_.back()).norm() >= kMergeDistanceM) v_.push_back(p);
  if (v_.size() < 2) throw std::invalid_argument("a frame needs at least 2 distinct points");
  const std::size_t n = v_.size();
  s_.assign(n, 0.0);
  t_.resize(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const Vec2 e = v_[i + 1] - v_[i];
    s_[i + 1] = s_[i] + e.norm();
    t_[i] = e.normalized();
  }
  n_.resize(n);
  n_[0] = left_normal(t_[0]);
  n_[n - 1] = left_normal(t_[n - 2]);
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const Vec2 a = left_normal(t_[i - 1]), b = left_normal(t_[i]);
    Vec2 m = a + b;
    const double c = m.norm() / 2.0;  // cos of half the turn angle
    if (c < 1.0 / kMaxMiterScale) {
      n_[i] = (m.norm() > 0 ? m.normalized() : a) * kMaxMiterScale;
    } else {
      n_[i] = m.normalized() / c;
    }
  }
}

std::size_t segment_index(const std::vector<double>& arc, double s) {
  auto it = std::upper_bound(arc.begin(), arc.end(), s);
  const std::size_t i = it == arc.begin() ? 0 : static_cast<std::size_t>(it - arc.begin()) - 1;
  return std::min(i, arc.size() - 2);
}

std::size_t CurvilinearFrame::segment_at(double s) const { return segment_index(s_, s); }

Vec2 CurvilinearFrame::point(double s, double d) const { return point_on_segment(segment_at(s), s, d); }

Vec2 CurvilinearFrame::point_on_segment(std::size_t i, double s, double d) const {
  const double L = s_[i + 1] - s_[i];
  const double lam = (s - s_[i]) / L;
  const bool extrapolate = lam < 0.0 || lam > 1.0;
  // Outside the polyline the offset follows the end normal, keeping the
  // extension straight.
  const Vec2 n = extrapolate ? (lam < 0.0 ? n_[i] : n_[i + 1]) : (1.0 - lam) * n_[i] + lam * n_[i + 1];
  return v_[i] + lam * (v_[i + 1] - v_[i]) + d * n;
}

Vec2 CurvilinearFrame::tangent(double s) const { return t_[segment_at(s)]; }
double CurvilinearFrame::heading(double s) const {
  const Vec2 t = tangent(s);
  return std::atan2(t.y(), t.x());
}

std::optional<FrenetPoint> CurvilinearFrame::project(const Vec2& p) const {
  const std::size_t nseg = v_.size() - 1;
  std::optional<FrenetPoint> best;
  double best_abs_d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < nseg; ++i) {
    const Vec2 t = t_[i], nu = left_normal(t);
    const Vec2 q = p - v_[i];
    const double d = q.dot(nu);
    if (std::abs(d) >= best_abs_d) continue;
    const double L = s_[i + 1] - s_[i];
    const bool first = i == 0, last = i + 1 == nseg;
    // Ends extrapolate along the end normal (as point() does).
    const Vec2 na = n_[i], nb = n_[i + 1];
    const double ta = na.dot(t), tb = nb.dot(t);
    const double denom = L + d * (tb - ta);
    if (denom <= 0) continue;
    double lam = (q.dot(t) - d * ta) / denom;
    if (lam < 0.0) {
      if (!first) continue;
      lam = (q.dot(t) - d * ta) / L;  // constant normal n_0 before the start
    } else if (lam > 1.0) {
      if (!last) continue;
      lam = (q.dot(t) - d * tb) / L;  // constant normal n_end past the end
      if (lam < 1.0) lam = 1.0;
    }
    best_abs_d = std::abs(d);
    best = FrenetPoint{s_[i] + lam * L, d};
  }
  return best;
}

}  // namespace umbra
