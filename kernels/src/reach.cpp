#include "umbra/kernels/reach.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace umbra::kernels {
namespace {
inline bool bit(const std::uint64_t* b, int c) { return (b[c / 64] >> (c % 64)) & 1u; }
}  // namespace

bool reach_from_row(const float* __restrict src, float* __restrict dst, int cols, int offset, float cost0_s,
                    float cost1_s) {
  const int lo = std::max(0, -offset), hi = std::min(cols, cols - offset);
  // Branch-free, the rise as a max reduction (a NaN from -inf - -inf is
  // ignored by max): the loop vectorises (-fopenmp-simd).
  float rise = 0.0f, cost = cost0_s + cost1_s * static_cast<float>(lo);
#pragma omp simd reduction(max : rise)
  for (int c = lo; c < hi; ++c) {
    const float cand = src[c + offset] - (cost + cost1_s * static_cast<float>(c - lo));
    rise = std::max(rise, cand - dst[c]);
    dst[c] = std::max(dst[c], cand);
  }
  return rise > 0.0f;
}

bool reach_along_row(float* __restrict v, int cols, float step_s, float* __restrict scratch) {
  float rise = 0.0f;
  for (int shift = 1; shift < cols; shift *= 2) {
    const float cost = step_s * static_cast<float>(shift);
#pragma omp simd
    for (int c = 0; c < cols; ++c) scratch[c] = v[c];
#pragma omp simd reduction(max : rise)
    for (int c = shift; c < cols; ++c) {  // from the left
      const float cand = scratch[c - shift] - cost;
      rise = std::max(rise, cand - v[c]);
      v[c] = std::max(v[c], cand);
    }
#pragma omp simd reduction(max : rise)
    for (int c = 0; c < cols - shift; ++c) {  // from the right
      const float cand = scratch[c + shift] - cost;
      rise = std::max(rise, cand - v[c]);
      v[c] = std::max(v[c], cand);
    }
  }
  return rise > 0.0f;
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
  float hi = kNoReach, lo = std::numeric_limits<float>::infinity();
#pragma omp simd reduction(max : hi) reduction(min : lo)
  for (int c = 0; c < cols; ++c) {
    v[c] = v[c] < floor_s ? kNoReach : v[c];
    hi = std::max(hi, v[c]);
    lo = std::min(lo, v[c]);
  }
  return lo >= top ? RowKind::full : hi != kNoReach ? RowKind::mixed : RowKind::none;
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
