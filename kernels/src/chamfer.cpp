#include "umbra/kernels/chamfer.hpp"

#include <cmath>
#include <cstddef>
#include <limits>

namespace umbra::kernels {

// Per cell, in registers: the 9 directions, their pseudo-angles
// copysign(1 - dot / l1, cross) from the straight step (monotone in the
// angle, no atan2), the order check, then per neighbouring pair 1 - cos.
// Branch-free, so the loop vectorises across the row's cells.
void gap_keys(const float* x, const float* y, int cols, int row, int c_begin, int c_end, double* key) {
#if defined(UMBRA_CHECK_PRECONDITIONS)
  // Sanitizer builds: a source off the grid would read a neighbouring
  // lane's cells of the same flat array, which no sanitizer sees; trap.
  if (row < 2 || c_begin < 2 || c_end > cols - 2) __builtin_trap();
#endif
  constexpr double kInf = std::numeric_limits<double>::infinity();
  constexpr int kStraight = 4;  // kGapSources[4] = {1, 0}
  const std::ptrdiff_t n = cols;
#pragma omp simd
  for (int c = c_begin; c < c_end; ++c) {
    const std::ptrdiff_t b = row * n + c;
    double vx[kGapDirections], vy[kGapDirections];
#pragma GCC unroll 9
    for (int k = 0; k < kGapDirections; ++k) {
      const std::ptrdiff_t a = b - kGapSources[k][0] * n + kGapSources[k][1];
      vx[k] = static_cast<double>(x[b]) - x[a];
      vy[k] = static_cast<double>(y[b]) - y[a];
    }
    const double rx = vx[kStraight], ry = vy[kStraight];
    bool ok = true;
    double prev = -kInf, k1 = 0;
#pragma GCC unroll 9
    for (int k = 0; k < kGapDirections; ++k) {
      const double cx = rx * vx[k] + ry * vy[k], cy = rx * vy[k] - ry * vx[k], l1 = std::abs(cx) + std::abs(cy);
      ok = ok & (l1 > 0) & (l1 < kInf);
      const double p = std::copysign(1.0 - cx / l1, cy);
      ok = ok & !(p < prev);
      prev = p;
    }
    double norm_prev = std::sqrt(vx[0] * vx[0] + vy[0] * vy[0]);
#pragma GCC unroll 9
    for (int k = 1; k < kGapDirections; ++k) {
      const double norm = std::sqrt(vx[k] * vx[k] + vy[k] * vy[k]);
      ok = ok & !(vx[k - 1] * vy[k] - vy[k - 1] * vx[k] < 0);
      const double g = 1.0 - (vx[k - 1] * vx[k] + vy[k - 1] * vy[k]) / (norm_prev * norm);
      k1 = g > k1 ? g : k1;
      norm_prev = norm;
    }
    key[c] = ok ? k1 : kInf;
  }
}

double affine_excess(const float* x, const float* y, const float* xs, const float* ys, int n, int c0, double nx,
                     double ny, double a, double b) {
  double over = 0;
#pragma omp simd reduction(max : over)
  for (int i = 0; i < n; ++i) {
    const double dx = static_cast<double>(x[i]) - xs[i], dy = static_cast<double>(y[i]) - ys[i];
    const double e = a + b * (c0 + i) - (dx * nx + dy * ny);
    over = e > over ? e : over;
  }
  return over;
}

}  // namespace umbra::kernels
