#include "umbra/kernels/bitgrid.hpp"

#include <algorithm>
#include <bit>
#include <cstring>

namespace umbra::kernels {
namespace {
using u64 = std::uint64_t;
inline u64* row(u64* b, int r, int words) { return b + static_cast<std::size_t>(r) * static_cast<std::size_t>(words); }
inline const u64* row(const u64* b, int r, int words) {
  return b + static_cast<std::size_t>(r) * static_cast<std::size_t>(words);
}
}  // namespace

// Window OR of width W = k + 1 by doubling: y_P[r] = OR in[r-P+1 .. r] for the
// largest power of two P <= W, then out[r] = y_P[r] | y_P[r - (W - P)].
void dilate_forward(const u64* in, int rows, int words, int k, u64* out, u64* overflow) {
  const std::size_t n = static_cast<std::size_t>(rows) * static_cast<std::size_t>(words);
  if (overflow) {
    // Virtual row rows+o sees in[rows+o-k .. rows-1].
    for (int o = k - 1; o >= 0; --o) {
      u64* dst = row(overflow, o, words);
      const int src = rows + o - k;
      for (int w = 0; w < words; ++w) {
        u64 v = o + 1 < k ? row(overflow, o + 1, words)[w] : (rows > 0 ? row(in, rows - 1, words)[w] : 0);
        if (src >= 0) v |= row(in, src, words)[w];
        dst[w] = v;
      }
    }
  }
  std::memcpy(out, in, n * sizeof(u64));
  if (k <= 0 || rows == 0) return;
  const int W = k + 1;
  int P = 1;
  while (P * 2 <= W) {
    for (int r = rows - 1; r >= P; --r) {
      u64* d = row(out, r, words);
      const u64* s = row(out, r - P, words);
      for (int w = 0; w < words; ++w) d[w] |= s[w];
    }
    P *= 2;
  }
  const int rest = W - P;
  if (rest > 0) {
    for (int r = rows - 1; r >= rest; --r) {
      u64* d = row(out, r, words);
      const u64* s = row(out, r - rest, words);
      for (int w = 0; w < words; ++w) d[w] |= s[w];
    }
  }
}

void dilate_backward(const u64* in, int rows, int words, int k, u64* out, u64* overflow) {
  const std::size_t n = static_cast<std::size_t>(rows) * static_cast<std::size_t>(words);
  if (overflow) {
    // Virtual row -1-o sees in[0 .. k-1-o].
    for (int o = k - 1; o >= 0; --o) {
      u64* dst = row(overflow, o, words);
      const int src = k - 1 - o;
      for (int w = 0; w < words; ++w) {
        u64 v = o + 1 < k ? row(overflow, o + 1, words)[w] : (rows > 0 ? row(in, 0, words)[w] : 0);
        if (src < rows) v |= row(in, src, words)[w];
        dst[w] = v;
      }
    }
  }
  std::memcpy(out, in, n * sizeof(u64));
  if (k <= 0 || rows == 0) return;
  const int W = k + 1;
  int P = 1;
  while (P * 2 <= W) {
    for (int r = 0; r + P < rows; ++r) {
      u64* d = row(out, r, words);
      const u64* s = row(out, r + P, words);
      for (int w = 0; w < words; ++w) d[w] |= s[w];
    }
    P *= 2;
  }
  const int rest = W - P;
  if (rest > 0) {
    for (int r = 0; r + rest < rows; ++r) {
      u64* d = row(out, r, words);
      const u64* s = row(out, r + rest, words);
      for (int w = 0; w < words; ++w) d[w] |= s[w];
    }
  }
}

void spread_lateral(u64* bits, int rows, int words, int cols, int k) {
  if (k <= 0) return;
  for (int r = 0; r < rows; ++r) {
    u64* b = row(bits, r, words);
    for (int step = 0; step < k; ++step) {
      // One column each way per pass, carrying across words.
      u64 carry_up = 0;
      u64 prev[8];
      const int nw = std::min(words, 8);
      for (int w = 0; w < nw; ++w) prev[w] = b[w];
      for (int w = 0; w < nw; ++w) {
        const u64 up = (prev[w] << 1) | carry_up;
        carry_up = prev[w] >> 63;
        const u64 down = (prev[w] >> 1) | (w + 1 < nw ? prev[w + 1] << 63 : 0);
        b[w] = prev[w] | up | down;
      }
    }
    const int full = cols / 64, tail = cols % 64;
    if (full < words) {
      if (tail) b[full] &= (u64{1} << tail) - 1;
      for (int w = full + (tail ? 1 : 0); w < words; ++w) b[w] = 0;
    }
  }
}

void and_not_and(u64* a, const u64* b, const u64* valid, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) a[i] = a[i] & ~b[i] & valid[i];
}

namespace {
// Whether the first `cols` bits of a row are all set.
bool row_full(const u64* x, int cols) {
  const int full = cols / 64, tail = cols % 64;
  for (int w = 0; w < full; ++w)
    if (x[w] != ~u64{0}) return false;
  return tail == 0 || (x[full] & ((u64{1} << tail) - 1)) == (u64{1} << tail) - 1;
}
}  // namespace

double weighted_sum(const u64* bits, const float* weight, int rows, int cols, int words, const double* row_total) {
  double sum = 0;
  for (int r = 0; r < rows; ++r) {
    const u64* b = row(bits, r, words);
    if (row_total && row_full(b, cols)) {
      sum += row_total[r];
      continue;
    }
    const float* wr = weight + static_cast<std::size_t>(r) * static_cast<std::size_t>(cols);
    for (int w = 0; w < words; ++w) {
      u64 x = b[w];
      while (x) {
        const int i = std::countr_zero(x);
        sum += wr[w * 64 + i];
        x &= x - 1;
      }
    }
  }
  return sum;
}

double weighted_sum_and(const u64* a, const u64* bb, const float* weight, int rows, int cols, int words,
                        const double* row_total) {
  double sum = 0;
  for (int r = 0; r < rows; ++r) {
    const u64* x0 = row(a, r, words);
    const u64* y0 = row(bb, r, words);
    if (row_total && row_full(x0, cols) && row_full(y0, cols)) {
      sum += row_total[r];
      continue;
    }
    const float* wr = weight + static_cast<std::size_t>(r) * static_cast<std::size_t>(cols);
    for (int w = 0; w < words; ++w) {
      u64 x = x0[w] & y0[w];
      while (x) {
        const int i = std::countr_zero(x);
        sum += wr[w * 64 + i];
        x &= x - 1;
      }
    }
  }
  return sum;
}

}  // namespace umbra::kernels
