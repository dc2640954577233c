#include "umbra/kernels/visibility.hpp"

#include <algorithm>
#include <cmath>

namespace umbra::kernels {
namespace {

constexpr float kDiamondTurn = 4.0f;  // diamond angle of a full turn

// Unit-diamond direction (|x| + |y| = 1) of diamond angle p.
inline void diamond_dir(float p, float& x, float& y) {
  if (p >= kDiamondTurn) p -= kDiamondTurn;
  if (p < 2.0f) {
    x = 1.0f - p;
    y = 1.0f - std::abs(x);
  } else {
    x = p - 3.0f;
    y = -(1.0f - std::abs(x));
  }
}

inline float cross(float ax, float ay, float bx, float by) { return ax * by - ay * bx; }

// Calls f(bin, p_lo, p_hi) for each bin overlapped by the diamond-angle span
// [p0, p1] (p1 may exceed 4 when the span wraps), with the overlap clipped.
template <class F>
inline void for_bins(const PolarView& v, float p0, float p1, F&& f) {
  const float per = static_cast<float>(v.bins) / kDiamondTurn;
  int b0 = static_cast<int>(p0 * per);
  int b1 = static_cast<int>(p1 * per);
  b1 = std::min(b1, b0 + v.bins - 1);
  for (int b = b0; b <= b1; ++b) {
    const float lo = std::max(p0, static_cast<float>(b) / per);
    const float hi = std::min(p1, static_cast<float>(b + 1) / per);
    f(b % v.bins, lo, hi);
  }
}

// The segment's parameter t where the ray of diamond angle p crosses it.
inline float ray_t(float ax, float ay, float dx, float dy, float p) {
  float ux, uy;
  diamond_dir(p, ux, uy);
  const float den = cross(ux, uy, dx, dy);
  if (den == 0.0f) return 0.0f;
  return std::clamp(-cross(ux, uy, ax, ay) / den, 0.0f, 1.0f);
}

// Diamond-angle span [p0, p1] (p1 >= p0, p1 - p0 < 2) of a segment seen from
// the origin, with the segment oriented counter-clockwise.
inline bool segment_span(float& ax, float& ay, float& bx, float& by, float& p0, float& p1) {
  const float c = cross(ax, ay, bx, by);
  if (c == 0.0f) return false;  // through the sensor or a point: no angular extent
  if (c < 0.0f) {
    std::swap(ax, bx);
    std::swap(ay, by);
  }
  p0 = diamond_angle(ax, ay);
  p1 = diamond_angle(bx, by);
  if (p1 < p0) p1 += kDiamondTurn;
  return true;
}

// Squared minimum distance to the origin of the segment part t in [t0, t1].
inline float min_dist2(float ax, float ay, float dx, float dy, float t0, float t1) {
  if (t0 > t1) std::swap(t0, t1);
  const float dd = dx * dx + dy * dy;
  float t = dd > 0 ? -(ax * dx + ay * dy) / dd : 0.0f;
  t = std::clamp(t, t0, t1);
  const float px = ax + t * dx, py = ay + t * dy;
  return px * px + py * py;
}

inline bool bin_in_fov(const PolarView& v, int b) {
  if (v.cos_half_fov < -1.0f) return true;
  float ux, uy;
  diamond_dir((static_cast<float>(b) + 0.5f) * kDiamondTurn / static_cast<float>(v.bins), ux, uy);
  const float n = std::sqrt(ux * ux + uy * uy);
  // Half a bin of slack: a bin partly inside the field of view counts.
  return (ux * v.hx + uy * v.hy) / n >= v.cos_half_fov - 8.0f / static_cast<float>(v.bins);
}

}  // namespace

int bins_for(float range_m, float max_width_m) {
  return std::max(64, static_cast<int>(std::ceil(8.0f * range_m / max_width_m)));
}

void depth_clear(std::span<float> depth2, const PolarView& v) {
  std::fill(depth2.begin(), depth2.end(), v.range_m * v.range_m);
}

void depth_add_segment(std::span<float> depth2, std::span<std::int32_t> owner, const PolarView& v, float ax,
                       float ay, float bx, float by, std::int32_t id) {
  ax -= v.sx, ay -= v.sy, bx -= v.sx, by -= v.sy;
  float p0, p1;
  if (!segment_span(ax, ay, bx, by, p0, p1)) return;
  const float dx = bx - ax, dy = by - ay;
  const float reach2 = v.range_m * v.range_m;
  if (min_dist2(ax, ay, dx, dy, 0.0f, 1.0f) >= reach2) return;
  for_bins(v, p0, p1, [&](int b, float lo, float hi) {
    const float t0 = lo == p0 ? 0.0f : ray_t(ax, ay, dx, dy, lo);
    const float t1 = hi == p1 ? 1.0f : ray_t(ax, ay, dx, dy, hi);
    const float d2 = min_dist2(ax, ay, dx, dy, t0, t1);
    if (d2 < depth2[static_cast<std::size_t>(b)]) {
      depth2[static_cast<std::size_t>(b)] = d2;
      if (!owner.empty()) owner[static_cast<std::size_t>(b)] = id;
    }
  });
}

namespace {
// Nearest squared distance of a circle along the bins of its tangent span.
template <class F>
inline void circle_bins(const PolarView& v, float cx, float cy, float r, F&& f) {
  const float D2 = cx * cx + cy * cy, D = std::sqrt(D2);
  const float s = r / D, c = std::sqrt(std::max(0.0f, 1.0f - s * s));
  // Tangent directions: the centre direction rotated by -/+ asin(r/D).
  const float lx = cx * c + cy * s, ly = -cx * s + cy * c;
  const float hx = cx * c - cy * s, hy = cx * s + cy * c;
  const float p0 = diamond_angle(lx, ly);
  float p1 = diamond_angle(hx, hy);
  if (p1 < p0) p1 += kDiamondTurn;
  const float pc = diamond_angle(cx, cy);
  const float pcu = pc < p0 ? pc + kDiamondTurn : pc;
  for_bins(v, p0, p1, [&](int b, float lo, float hi) {
    float d2;
    if (pcu >= lo && pcu <= hi) {
      d2 = (D - r) * (D - r);
    } else {
      // The bearing in this bin nearest the centre is at the nearer edge.
      float ux, uy;
      diamond_dir(pcu < lo ? lo : hi, ux, uy);
      const float un = std::sqrt(ux * ux + uy * uy);
      const float cosd = (ux * cx + uy * cy) / (un * D), sind = cross(ux, uy, cx, cy) / (un * D);
      const float q = r * r - D2 * sind * sind;
      const float dist = D * cosd - std::sqrt(std::max(0.0f, q));
      d2 = dist * dist;
    }
    f(b, d2);
  });
}
}  // namespace

void depth_add_circle(std::span<float> depth2, std::span<std::int32_t> owner, const PolarView& v, float cx,
                      float cy, float r, std::int32_t id) {
  cx -= v.sx, cy -= v.sy;
  const float D2 = cx * cx + cy * cy;
  if (D2 <= r * r) {  // the sensor is inside: nothing is visible
    std::fill(depth2.begin(), depth2.end(), 0.0f);
    if (!owner.empty()) std::fill(owner.begin(), owner.end(), id);
    return;
  }
  const float D = std::sqrt(D2);
  if (D - r >= v.range_m) return;
  circle_bins(v, cx, cy, r, [&](int b, float d2) {
    if (d2 < depth2[static_cast<std::size_t>(b)]) {
      depth2[static_cast<std::size_t>(b)] = d2;
      if (!owner.empty()) owner[static_cast<std::size_t>(b)] = id;
    }
  });
}

// Relative slack so that an occluder's own edges compare equal to the depth
// they wrote (float rounding would otherwise hide them from themselves).
constexpr float kSelfSlack = 1.0f + 1e-5f;

bool segment_visible(std::span<const float> depth2, const PolarView& v, float ax, float ay, float bx, float by) {
  ax -= v.sx, ay -= v.sy, bx -= v.sx, by -= v.sy;
  float p0, p1;
  if (!segment_span(ax, ay, bx, by, p0, p1)) return false;
  const float dx = bx - ax, dy = by - ay;
  bool vis = false;
  for_bins(v, p0, p1, [&](int b, float lo, float hi) {
    if (vis || !bin_in_fov(v, b)) return;
    const float t0 = lo == p0 ? 0.0f : ray_t(ax, ay, dx, dy, lo);
    const float t1 = hi == p1 ? 1.0f : ray_t(ax, ay, dx, dy, hi);
    const float d2 = min_dist2(ax, ay, dx, dy, t0, t1);
    vis = d2 < v.range_m * v.range_m && d2 <= depth2[static_cast<std::size_t>(b)] * kSelfSlack;
  });
  return vis;
}

bool circle_visible(std::span<const float> depth2, const PolarView& v, float cx, float cy, float r) {
  cx -= v.sx, cy -= v.sy;
  if (cx * cx + cy * cy <= r * r) return true;
  bool vis = false;
  circle_bins(v, cx, cy, r, [&](int b, float d2) {
    if (!vis && bin_in_fov(v, b))
      vis = d2 < v.range_m * v.range_m && d2 <= depth2[static_cast<std::size_t>(b)] * kSelfSlack;
  });
  return vis;
}

bool point_visible(std::span<const float> depth2, const PolarView& v, float x, float y) {
  if (v.bins <= 0 || depth2.size() < static_cast<std::size_t>(v.bins)) return false;
  const float dx = x - v.sx, dy = y - v.sy;
  const float r2 = dx * dx + dy * dy;
  if (!(r2 < v.range_m * v.range_m)) return false;
  const float per = static_cast<float>(v.bins) / kDiamondTurn;
  const int bin = std::min(static_cast<int>(diamond_angle(dx, dy) * per), v.bins - 1);
  if (!(r2 < depth2[static_cast<std::size_t>(bin)])) return false;
  return v.cos_half_fov < -1.0f || (dx * v.hx + dy * v.hy) >= v.cos_half_fov * std::sqrt(r2);
}

void visibility_cells(const PolarView& v, std::span<const float> depth2, const float* cx, const float* cy,
                      int rows, int cols, int words, std::uint64_t* visible, std::uint64_t* in_range) {
  const float per = static_cast<float>(v.bins) / kDiamondTurn;
  const float range2 = v.range_m * v.range_m;
  const bool fov = v.cos_half_fov >= -1.0f;
  const float* depth = depth2.data();
  const int last_bin = v.bins - 1;
  for (int r = 0; r < rows; ++r) {
    const float* x = cx + static_cast<std::size_t>(r) * static_cast<std::size_t>(cols);
    const float* y = cy + static_cast<std::size_t>(r) * static_cast<std::size_t>(cols);
    std::uint64_t* vrow = visible + static_cast<std::size_t>(r) * static_cast<std::size_t>(words);
    std::uint64_t* irow = in_range + static_cast<std::size_t>(r) * static_cast<std::size_t>(words);
    for (int w = 0; w < words; ++w) {
      const int c0 = w * 64, c1 = std::min(cols, c0 + 64);
      std::uint64_t vb = 0, ib = 0;
      for (int c = c0; c < c1; ++c) {
        const float dx = x[c] - v.sx, dy = y[c] - v.sy;
        const float r2 = dx * dx + dy * dy;
        const float p = diamond_angle(dx, dy);
        const int bin = std::min(static_cast<int>(p * per), last_bin);
        bool vis = r2 < depth[bin];
        if (fov) vis = vis && (dx * v.hx + dy * v.hy) >= v.cos_half_fov * std::sqrt(r2);
        vb |= static_cast<std::uint64_t>(vis) << (c - c0);
        ib |= static_cast<std::uint64_t>(r2 < range2) << (c - c0);
      }
      vrow[w] = vb;
      irow[w] = ib;
    }
  }
}

}  // namespace umbra::kernels
