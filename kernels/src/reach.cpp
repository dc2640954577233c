#include "umbra/kernels/reach.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace umbra::kernels {
namespace {
inline bool bit(const std::uint64_t* b, int c) { return (b[c / 64] >> (c % 64)) & 1u; }

// Explicit SIMD over columns with GCC's vector extensions (GCC and Clang):
// the rows are short, and GCC at -O2 (very cheap cost model) leaves loops
// that need an epilogue scalar. 8 floats per vector; the tails are scalar.
// Only max and min combine lanes: the results do not depend on the width.
using v8f = float __attribute__((vector_size(32)));
constexpr int kW = 8;
inline v8f load(const float* p) {
  v8f v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store(float* p, v8f v) { std::memcpy(p, &v, sizeof v); }
// b where b > a, else a: a NaN in b (from -inf - -inf) keeps a.
inline v8f vmax(v8f a, v8f b) { return b > a ? b : a; }
inline float hmax(v8f v) {
  float m = v[0];
  for (int k = 1; k < kW; ++k) m = std::max(m, v[k]);
  return m;
}
inline float hmin(v8f v) {
  float m = v[0];
  for (int k = 1; k < kW; ++k) m = std::min(m, v[k]);
  return m;
}
constexpr v8f kIota = {0, 1, 2, 3, 4, 5, 6, 7};

// dst[c] = max(dst[c], src[c + offset] - cost(c)) for c in [lo, hi), cost(c)
// = cost0 + cost1 * c; returns the largest rise (0 when none).
float max_into(float* __restrict dst, const float* __restrict src, int offset, int lo, int hi, float cost0,
               float cost1) {
  v8f rise = {};
  int c = lo;
  for (; c + kW <= hi; c += kW) {
    const v8f cand = load(src + c + offset) - (cost0 + cost1 * (kIota + static_cast<float>(c)));
    const v8f d = load(dst + c);
    rise = vmax(rise, cand - d);
    store(dst + c, vmax(d, cand));
  }
  float r = hmax(rise);
  for (; c < hi; ++c) {
    const float cand = src[c + offset] - (cost0 + cost1 * static_cast<float>(c));
    if (cand > dst[c]) r = std::max(r, cand - dst[c]), dst[c] = cand;
  }
  return r;
}
}  // namespace

bool reach_from_row(const float* __restrict src, float* __restrict dst, int cols, int offset, float cost0_s,
                    float cost1_s) {
  const int lo = std::max(0, -offset), hi = std::min(cols, cols - offset);
  return max_into(dst, src, offset, lo, hi, cost0_s, cost1_s) > 0.0f;
}

bool reach_along_row(float* __restrict v, int cols, float step_s, float* __restrict scratch) {
  float rise = 0.0f;
  for (int shift = 1; shift < cols; shift *= 2) {
    const float cost = step_s * static_cast<float>(shift);
    std::copy(v, v + cols, scratch);
    rise = std::max(rise, max_into(v, scratch, -shift, shift, cols, cost, 0.0f));     // from the left
    rise = std::max(rise, max_into(v, scratch, shift, 0, cols - shift, cost, 0.0f));  // from the right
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
  v8f hi = kNoReach + v8f{}, lo = std::numeric_limits<float>::infinity() + v8f{};
  int c = 0;
  for (; c + kW <= cols; c += kW) {
    v8f x = load(v + c);
    x = x < floor_s ? kNoReach + v8f{} : x;
    store(v + c, x);
    hi = vmax(hi, x);
    lo = x < lo ? x : lo;
  }
  float h = hmax(hi), l = hmin(lo);
  for (; c < cols; ++c) {
    if (v[c] < floor_s) v[c] = kNoReach;
    h = std::max(h, v[c]);
    l = std::min(l, v[c]);
  }
  return l >= top ? RowKind::full : h != kNoReach ? RowKind::mixed : RowKind::none;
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
