#include "umbra/kernels/visibility.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace umbra::kernels {
namespace {

constexpr float kDiamondTurn = 4.0f;  // diamond angle of a full turn
// circle_in_view widens the radius by this fraction and this many metres.
constexpr float kInViewSlackFraction = 1e-3f, kInViewSlackM = 1e-3f;
// ... and keeps this far inside the field of view's edge, beyond the float
// error of point_visible's test there (rad).
constexpr double kInViewFovSlackRad = 1e-4;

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

// The cosine a bin centre's bearing must reach to count as in the field of
// view: half a bin of slack (a bin spans at most 8/B rad), added to the half
// angle, so a bin partly inside the field of view counts and one wholly
// outside does not. (The slack was once added to the cosine, which widens the
// field of view by up to sqrt(16/B) rad near 0 and 180 deg and let targets
// wholly outside it count as seen.) -2 for a 360 deg view.
inline float fov_bin_threshold(const PolarView& v) {
  if (v.cos_half_fov < -1.0f) return -2.0f;
  const float half = std::acos(std::clamp(v.cos_half_fov, -1.0f, 1.0f)) + 4.0f / static_cast<float>(v.bins);
  return half >= static_cast<float>(M_PI) ? -2.0f : std::cos(half);
}

inline bool bin_in_fov(const PolarView& v, int b, float threshold) {
  if (threshold < -1.0f) return true;
  float ux, uy;
  diamond_dir((static_cast<float>(b) + 0.5f) * kDiamondTurn / static_cast<float>(v.bins), ux, uy);
  const float n = std::sqrt(ux * ux + uy * uy);
  return (ux * v.hx + uy * v.hy) / n >= threshold;
}

}  // namespace

int bins_for(float range_m, float max_width_m) {
  return std::max(64, static_cast<int>(std::ceil(8.0f * range_m / max_width_m)));
}

void depth_clear(std::span<float> depth2, const PolarView& v) {
  std::fill(depth2.begin(), depth2.end(), v.range_m * v.range_m);
}

// Method: a z-buffer in polar coordinates. For every bin the segment spans,
// the part of the segment inside the bin (parameters t0..t1 where it crosses
// the bin's bounding rays) has a closed-form nearest distance, which lowers
// the bin's depth. O(bins spanned).
void depth_add_segment(std::span<float> depth2, std::span<std::int32_t> owner, const PolarView& v, float ax, float ay,
                       float bx, float by, std::int32_t id) {
  // Phase 1: the segment in sensor coordinates and its diamond-angle span.
  ax -= v.sx, ay -= v.sy, bx -= v.sx, by -= v.sy;
  float p0, p1;
  if (!segment_span(ax, ay, bx, by, p0, p1)) return;
  const float dx = bx - ax, dy = by - ay;
  const float reach2 = v.range_m * v.range_m;
  if (min_dist2(ax, ay, dx, dy, 0.0f, 1.0f) >= reach2) return;
  // Phase 2: per bin, the nearest point of the clipped part lowers the depth.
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
// Diamond-angle span [p0, p1] of the circle's tangent directions (the centre
// direction rotated by -/+ asin(r/D)); p1 may exceed 4 when it wraps.
inline void tangent_span(float cx, float cy, float r, float D, float& p0, float& p1) {
  const float s = r / D, c = std::sqrt(std::max(0.0f, 1.0f - s * s));
  const float lx = cx * c + cy * s, ly = -cx * s + cy * c;
  const float hx = cx * c - cy * s, hy = cx * s + cy * c;
  p0 = diamond_angle(lx, ly);
  p1 = diamond_angle(hx, hy);
  if (p1 < p0) p1 += kDiamondTurn;
}

// Nearest squared distance of a circle along the bins of its tangent span.
template <class F>
inline void circle_bins(const PolarView& v, float cx, float cy, float r, F&& f) {
  const float D2 = cx * cx + cy * cy, D = std::sqrt(D2);
  float p0, p1;
  tangent_span(cx, cy, r, D, p0, p1);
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

void depth_add_circle(std::span<float> depth2, std::span<std::int32_t> owner, const PolarView& v, float cx, float cy,
                      float r, std::int32_t id) {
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
  const float fov = fov_bin_threshold(v);
  bool vis = false;
  for_bins(v, p0, p1, [&](int b, float lo, float hi) {
    if (vis || !bin_in_fov(v, b, fov)) return;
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
  const float fov = fov_bin_threshold(v);
  bool vis = false;
  circle_bins(v, cx, cy, r, [&](int b, float d2) {
    if (!vis && bin_in_fov(v, b, fov))
      vis = d2 < v.range_m * v.range_m && d2 <= depth2[static_cast<std::size_t>(b)] * kSelfSlack;
  });
  return vis;
}

// Method: the circle's farthest distance from the sensor, D + r, against
// the depth of every bin of its tangent span, widened by
// kInViewSlackFraction and kInViewSlackM so that float rounding of the
// tangent bearings cannot drop an edge bin (the bins as for_bins counts
// them, with an early exit). A bin's
// depth is its nearest occluder, so a point nearer than that is in view
// wherever it lies in the bin. Field of view: the span's edges within the
// half angle less kInViewFovSlackRad, in double. O(bins spanned), stopping
// at the first bin that fails.
bool circle_in_view(std::span<const float> depth2, const PolarView& v, float cx, float cy, float r) {
  // Phase 1: the circle (widened) off the sensor and within range.
  if (v.bins <= 0 || depth2.size() < static_cast<std::size_t>(v.bins) || !(r >= 0)) return false;
  cx -= v.sx, cy -= v.sy;
  const float wide = r * (1.0f + kInViewSlackFraction) + kInViewSlackM;
  const float D = std::sqrt(cx * cx + cy * cy);
  if (!(D > wide)) return false;  // the sensor inside it, or too close to tell
  const float far2 = (D + wide) * (D + wide);
  if (!(far2 < v.range_m * v.range_m)) return false;
  // Phase 2: the field of view, in double (float acos near 1 is off by up to 3e-4 rad).
  if (!(v.cos_half_fov < -1.0f)) {
    const double x = cx, y = cy;
    const double off =
        std::atan2(std::fabs(x * v.hy - y * v.hx), x * v.hx + y * v.hy) + std::asin(static_cast<double>(wide) / D);
    if (!(off + kInViewFovSlackRad <= std::acos(std::clamp(static_cast<double>(v.cos_half_fov), -1.0, 1.0))))
      return false;
  }
  // Phase 3: every bin of the tangent span nearer than the farthest point.
  float p0, p1;
  tangent_span(cx, cy, wide, D, p0, p1);
  const float per = static_cast<float>(v.bins) / kDiamondTurn;
  const int b0 = static_cast<int>(p0 * per), b1 = std::min(static_cast<int>(p1 * per), b0 + v.bins - 1);
  for (int b = b0; b <= b1; ++b)
    if (!(far2 < depth2[static_cast<std::size_t>(b % v.bins)])) return false;
  return true;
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

namespace {
// Bits of 8 flags (bytes 0 or 1) in one multiply: flag k lands in bit k.
inline std::uint64_t pack8(const std::uint8_t* f) {
  std::uint64_t x;
  std::memcpy(&x, f, 8);
  return (x * 0x0102040810204080ull) >> 56;
}
// A lane's cells are tested in flat chunks of this many (row-major, rows
// contiguous), so the test loop is long enough to vectorise whatever the
// lane width; the flags then become row bits.
constexpr int kChunkCells = 1024;
}  // namespace

// Method: per cell centre, its bin by diamond angle and a compare with the
// bin's depth (a gather), in flat chunks so the loop vectorises; then the
// byte flags are packed into the row bitsets. Scratch: two chunk-sized byte
// buffers on the stack, no allocation.
void visibility_cells(const PolarView& v, std::span<const float> depth2, const float* cx, const float* cy, int rows,
                      int cols, int words, std::uint64_t* visible, std::uint64_t* in_range) {
  const float per = static_cast<float>(v.bins) / kDiamondTurn;
  const float range2 = v.range_m * v.range_m;
  // For 360 deg cos_half_fov is -2, so the field-of-view test holds for every
  // cell: the loop needs no branch on it.
  const float hx = v.hx, hy = v.hy, cos_half = v.cos_half_fov, sx = v.sx, sy = v.sy;
  const float* depth = depth2.data();
  const int last_bin = v.bins - 1;
  // Whole rows per chunk (at least one), plus 8 bytes of slack for pack8.
  alignas(64) std::uint8_t vis[kChunkCells + 8], inr[kChunkCells + 8];
  const int rows_per_chunk = std::max(1, kChunkCells / std::max(1, cols));
  for (int r0 = 0; r0 < rows; r0 += rows_per_chunk) {
    const int r1 = std::min(rows, r0 + rows_per_chunk);
    const std::size_t first = static_cast<std::size_t>(r0) * static_cast<std::size_t>(cols);
    const int n_total = (r1 - r0) * cols;
    for (int done = 0; done < n_total; done += kChunkCells) {
      const int n = std::min(kChunkCells, n_total - done);
      const float* x = cx + first + static_cast<std::size_t>(done);
      const float* y = cy + first + static_cast<std::size_t>(done);
      std::uint8_t* vv = vis;
      std::uint8_t* ii = inr;
      // Phase 1: visible and in-range flags of the chunk's cells (SIMD).
#pragma omp simd
      for (int k = 0; k < n; ++k) {
        const float dx = x[k] - sx, dy = y[k] - sy;
        const float r2 = dx * dx + dy * dy;
        const int bin = std::min(static_cast<int>(diamond_angle(dx, dy) * per), last_bin);
        const bool in_fov = (dx * hx + dy * hy) >= cos_half * std::sqrt(r2);
        vv[k] = static_cast<std::uint8_t>((r2 < depth[bin]) & in_fov);
        ii[k] = static_cast<std::uint8_t>(r2 < range2);
      }
      for (int k = n; k < n + 8; ++k) vv[k] = ii[k] = 0;
      // Phase 2: flags to bits, row by row (a chunk holds whole rows unless a row is wider than the chunk).
      for (int k = 0; k < n;) {
        const int cell = done + k;
        const int r = r0 + cell / cols, c = cell % cols;
        const int run = std::min(cols - c, n - k);  // cells of row r in this chunk
        std::uint64_t* vrow = visible + static_cast<std::size_t>(r) * static_cast<std::size_t>(words);
        std::uint64_t* irow = in_range + static_cast<std::size_t>(r) * static_cast<std::size_t>(words);
        if (c == 0)
          for (int w = 0; w < words; ++w) vrow[w] = irow[w] = 0;
        for (int j = 0; j < run; j += 8) {
          const int col = c + j, m = std::min(8, run - j);
          const std::uint64_t keep = m == 8 ? 0xFFull : ((1ull << m) - 1);
          const std::uint64_t vb = pack8(vv + k + j) & keep, ib = pack8(ii + k + j) & keep;
          // col is a multiple of 8 (chunks hold whole rows or multiples of 8 cells), so 8 bits never straddle words.
          vrow[col / 64] |= vb << (col % 64);
          irow[col / 64] |= ib << (col % 64);
        }
        k += run;
      }
    }
  }
}

}  // namespace umbra::kernels
