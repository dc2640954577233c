#include "umbra/kernels/reach.hpp"

#include <algorithm>
#include <cmath>

namespace umbra::kernels {
namespace {
inline float dist(float ax, float ay, float bx, float by) {
  const float ex = ax - bx, ey = ay - by;
  return std::sqrt(ex * ex + ey * ey);
}
inline bool bit(const std::uint64_t* b, int c) { return (b[c / 64] >> (c % 64)) & 1u; }
}  // namespace

bool reach_from_row(const float* src, const float* sx, const float* sy, float* dst, const float* dx, const float* dy,
                    int cols, int offset, float cost_per_m) {
  const int lo = std::max(0, -offset), hi = std::min(cols, cols - offset);
  bool rose = false;
  // Branch-free body so the loop vectorises (-fno-math-errno for the sqrt).
  for (int c = lo; c < hi; ++c) {
    const int j = c + offset;
    const float cand = src[j] - cost_per_m * dist(dx[c], dy[c], sx[j], sy[j]);
    rose |= cand > dst[c];
    dst[c] = std::max(dst[c], cand);
  }
  return rose;
}

bool reach_along_row(float* v, const float* x, const float* y, int cols, float cost_per_m) {
  bool rose = false;
  // Left to right, then right to left: the best budget arriving from each
  // side, paying each step between neighbouring centres.
  for (int c = 1; c < cols; ++c) {
    const float cand = v[c - 1] - cost_per_m * dist(x[c], y[c], x[c - 1], y[c - 1]);
    if (cand > v[c]) {
      v[c] = cand;
      rose = true;
    }
  }
  for (int c = cols - 2; c >= 0; --c) {
    const float cand = v[c + 1] - cost_per_m * dist(x[c], y[c], x[c + 1], y[c + 1]);
    if (cand > v[c]) {
      v[c] = cand;
      rose = true;
    }
  }
  return rose;
}

bool reach_pairs(const float* src, float* dst, const std::int32_t* from, const std::int32_t* to, const float* cost_s,
                 std::size_t n) {
  bool rose = false;
  for (std::size_t k = 0; k < n; ++k) {
    const float cand = src[from[k]] - cost_s[k];
    if (cand > dst[to[k]]) {
      dst[to[k]] = cand;
      rose = true;
    }
  }
  return rose;
}

RowKind reach_floor(float* v, int cols, float floor_s, float top) {
  bool any = false, all_top = true;
  for (int c = 0; c < cols; ++c) {
    if (v[c] < floor_s) v[c] = kNoReach;
    any |= v[c] != kNoReach;
    all_top &= v[c] >= top;
  }
  return all_top ? RowKind::full : any ? RowKind::mixed : RowKind::none;
}

RowKind reach_finish_row(float* v, const std::uint64_t* valid, const std::uint64_t* visible, int cols, float mark_s,
                         std::uint64_t* occluded) {
  bool any = false, all_top = true;
  const int words = (cols + 63) / 64;
  std::fill(occluded, occluded + words, 0);
  for (int c = 0; c < cols; ++c) {
    v[c] = bit(visible, c) ? kNoReach : std::min(v[c], 0.0f);
    const bool reached = v[c] >= 0.0f;
    if (v[c] >= -mark_s && bit(valid, c)) occluded[c / 64] |= std::uint64_t{1} << (c % 64);
    any |= v[c] != kNoReach;
    all_top &= reached;
  }
  return all_top ? RowKind::full : any ? RowKind::mixed : RowKind::none;
}

}  // namespace umbra::kernels
