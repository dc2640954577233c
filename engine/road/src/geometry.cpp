#include "umbra/geometry.hpp"

#include <algorithm>
#include <cmath>

namespace umbra {

bool point_in_polygon(const std::vector<Vec2>& poly, const Vec2& p) {
  bool in = false;
  const std::size_t n = poly.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const Vec2& a = poly[i];
    const Vec2& b = poly[j];
    if ((a.y() > p.y()) != (b.y() > p.y())) {
      const double x = (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x();
      if (p.x() < x) in = !in;
    }
  }
  return in;
}

namespace {
// Bands per edge: about two edges per band on a polygon whose edges spread
// evenly in y; more bands only cost memory.
constexpr double kBandsPerEdge = 0.5;
}  // namespace

BandedPolygon::BandedPolygon(const std::vector<Vec2>& poly) {
  const std::size_t n = poly.size();
  if (n == 0) return;
  double y1 = poly[0].y();
  y0_ = y1;
  for (const Vec2& v : poly) {
    y0_ = std::min(y0_, v.y());
    y1 = std::max(y1, v.y());
  }
  bands_ = std::max(1, static_cast<int>(kBandsPerEdge * static_cast<double>(n)));
  inv_band_ = y1 > y0_ ? bands_ / (y1 - y0_) : 0.0;
  auto band = [&](double y) { return std::clamp(static_cast<int>((y - y0_) * inv_band_), 0, bands_ - 1); };
  std::vector<std::uint32_t> count(static_cast<std::size_t>(bands_) + 1, 0);
  for (int pass = 0; pass < 2; ++pass) {
    for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
      const int lo = band(std::min(poly[i].y(), poly[j].y())), hi = band(std::max(poly[i].y(), poly[j].y()));
      for (int b = lo; b <= hi; ++b) {
        if (pass == 0) ++count[static_cast<std::size_t>(b) + 1];
        else edges_[begin_[static_cast<std::size_t>(b)] + count[static_cast<std::size_t>(b)]++] = {poly[i], poly[j]};
      }
    }
    if (pass == 0) {
      for (int b = 0; b < bands_; ++b) count[static_cast<std::size_t>(b) + 1] += count[static_cast<std::size_t>(b)];
      begin_ = count;
      edges_.resize(begin_.back());
      std::fill(count.begin(), count.end(), 0);
    }
  }
}

bool BandedPolygon::contains(const Vec2& p) const {
  if (bands_ == 0) return false;
  const int b = std::clamp(static_cast<int>((p.y() - y0_) * inv_band_), 0, bands_ - 1);
  bool in = false;
  for (std::uint32_t e = begin_[static_cast<std::size_t>(b)]; e < begin_[static_cast<std::size_t>(b) + 1]; ++e) {
    const Vec2& a = edges_[e][0];
    const Vec2& c = edges_[e][1];
    if ((a.y() > p.y()) != (c.y() > p.y())) {
      const double x = (c.x() - a.x()) * (p.y() - a.y()) / (c.y() - a.y()) + a.x();
      if (p.x() < x) in = !in;
    }
  }
  return in;
}

double point_segment_distance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

namespace {
double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }
// Whether segments pq and uv meet (touching included) or come within eps.
bool segments_near(const Vec2& p, const Vec2& q, const Vec2& u, const Vec2& v, double eps) {
  if (std::max(u.x(), v.x()) < std::min(p.x(), q.x()) - eps || std::min(u.x(), v.x()) > std::max(p.x(), q.x()) + eps ||
      std::max(u.y(), v.y()) < std::min(p.y(), q.y()) - eps || std::min(u.y(), v.y()) > std::max(p.y(), q.y()) + eps)
    return false;  // their boxes are more than eps apart
  const double o1 = cross(q - p, u - p), o2 = cross(q - p, v - p), o3 = cross(v - u, p - u), o4 = cross(v - u, q - u);
  if (((o1 <= 0 && o2 >= 0) || (o1 >= 0 && o2 <= 0)) && ((o3 <= 0 && o4 >= 0) || (o3 >= 0 && o4 <= 0))) return true;
  return std::min({point_segment_distance(p, u, v), point_segment_distance(q, u, v), point_segment_distance(u, p, q),
                   point_segment_distance(v, p, q)}) <= eps;
}
}  // namespace

bool BandedPolygon::near_segment(const Vec2& a, const Vec2& b, double eps) const {
  if (bands_ == 0) return false;
  auto band = [&](double y) { return std::clamp(static_cast<int>((y - y0_) * inv_band_), 0, bands_ - 1); };
  const int lo = band(std::min(a.y(), b.y()) - eps), hi = band(std::max(a.y(), b.y()) + eps);
  for (std::uint32_t e = begin_[static_cast<std::size_t>(lo)]; e < begin_[static_cast<std::size_t>(hi) + 1]; ++e)
    if (segments_near(a, b, edges_[e][0], edges_[e][1], eps)) return true;
  return false;
}

double signed_area(const std::vector<Vec2>& poly) {
  double a = 0;
  const std::size_t n = poly.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) a += poly[j].x() * poly[i].y() - poly[i].x() * poly[j].y();
  return 0.5 * a;
}

std::vector<Vec2> primitive_outline(const ShapePrimitive& p) {
  switch (p.kind) {
    case ShapePrimitive::Kind::Rectangle: {
      const std::array<Vec2, 4> q = box_corners(p.center, p.orientation_rad, p.length_m, p.width_m);
      return {q.begin(), q.end()};
    }
    case ShapePrimitive::Kind::Polygon: return p.points;
    case ShapePrimitive::Kind::Circle: return {p.center};
  }
  return {};
}

std::array<Vec2, 4> box_corners(const Vec2& centre, double heading_rad, double length_m, double width_m) {
  const double c = std::cos(heading_rad), s = std::sin(heading_rad);
  const Vec2 u(c * length_m / 2, s * length_m / 2), v(-s * width_m / 2, c * width_m / 2);
  return {centre - u - v, centre + u - v, centre + u + v, centre - u + v};
}

std::optional<OrientedBox> obstacle_box(const Shape& shape, const Vec2& position, double orientation_rad) {
  if (shape.empty()) return std::nullopt;
  const ShapePrimitive& p = shape.front();
  OrientedBox b;
  Vec2 offset = p.center;  // in the obstacle's frame
  b.heading_rad = orientation_rad;
  switch (p.kind) {
    case ShapePrimitive::Kind::Rectangle:
      b.length_m = p.length_m;
      b.width_m = p.width_m;
      b.heading_rad += p.orientation_rad;
      break;
    case ShapePrimitive::Kind::Circle: b.length_m = b.width_m = 2 * p.radius_m; break;
    case ShapePrimitive::Kind::Polygon: {
      if (p.points.empty()) return std::nullopt;
      Vec2 lo = p.points.front(), hi = lo;
      for (const Vec2& q : p.points) {
        lo = lo.cwiseMin(q);
        hi = hi.cwiseMax(q);
      }
      offset = 0.5 * (lo + hi);
      b.length_m = hi.x() - lo.x();
      b.width_m = hi.y() - lo.y();
      break;
    }
  }
  const double c = std::cos(orientation_rad), s = std::sin(orientation_rad);
  b.centre = position + Vec2(c * offset.x() - s * offset.y(), s * offset.x() + c * offset.y());
  return b;
}

double wrap_angle(double a) {
  // Already in (-pi, pi]: std::remainder would return it unchanged (its
  // quotient rounds to 0, and the tie at pi to the even 0), at several times
  // the cost of the comparisons; the kinematic checks wrap small differences.
  if (a > -M_PI && a <= M_PI) return a;
  a = std::remainder(a, 2.0 * M_PI);
  if (a <= -M_PI) a += 2.0 * M_PI;
  return a;
}

bool boxes_overlap(const Vec2& c1, double h1, double l1, double w1, const Vec2& c2, double h2, double l2, double w2) {
  return boxes_overlap(c1, Vec2(std::cos(h1), std::sin(h1)), l1, w1, c2, Vec2(std::cos(h2), std::sin(h2)), l2, w2);
}

bool boxes_overlap(const Vec2& c1, const Vec2& dir1, double l1, double w1, const Vec2& c2, const Vec2& dir2, double l2,
                   double w2) {
  const Vec2 ax[4] = {dir1, {-dir1.y(), dir1.x()}, dir2, {-dir2.y(), dir2.x()}};
  const Vec2 d = c2 - c1;
  for (const Vec2& n : ax) {
    const double r1 = 0.5 * l1 * std::fabs(n.dot(ax[0])) + 0.5 * w1 * std::fabs(n.dot(ax[1]));
    const double r2 = 0.5 * l2 * std::fabs(n.dot(ax[2])) + 0.5 * w2 * std::fabs(n.dot(ax[3]));
    if (std::fabs(n.dot(d)) > r1 + r2) return false;
  }
  return true;
}

}  // namespace umbra
