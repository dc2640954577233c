// Bit-grid kernels (kernels/include/umbra/kernels/bitgrid.hpp) against
// brute force: random grids, a per-bit reference loop written here from each
// kernel's documented contract, compared bit for bit (weighted sums: against
// a per-cell loop in long double). Fixed seeds: deterministic.
//
// Layout (bitgrid.hpp): `rows` rows of `words` 64-bit words, bit c of a row is
// column c. The engine (engine/grid/src/grid_occlusion.cpp) always passes
// words = ceil(cols / 64) and keeps the bits past cols zero (everything it
// dilates, spreads or sums is masked by the valid bits); the tests generate
// inputs the same way unless a kernel's contract is word-wise (dilation,
// and_not_and: there every bit of every word is random).
#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "umbra/kernels/bitgrid.hpp"

namespace umbra {
namespace {

using u64 = std::uint64_t;
constexpr u64 kCanary = 0xC0FFEE15BADF00DDull;  // fills the words a kernel must not touch
constexpr int kGuard = 4;                       // canary words after every buffer

int words_for(int cols) { return (cols + 63) / 64; }

bool bit(const std::vector<u64>& g, int words, int r, int c) {
  return (g[static_cast<std::size_t>(r) * words + c / 64] >> (c % 64)) & 1u;
}

// Random words, each bit set with probability p (quantised to 1/256; p = 0:
// none, p = 1: all ones). One 32-bit draw per 4 bits.
std::vector<u64> random_bits(std::mt19937& rng, std::size_t n, double p) {
  std::vector<u64> v(n, 0);
  if (p <= 0) return v;
  if (p >= 1) return std::vector<u64>(n, ~u64{0});
  const auto threshold = static_cast<std::uint32_t>(p * 256.0);
  for (auto& w : v)
    for (int b = 0; b < 64; b += 4) {
      const std::uint32_t x = rng();
      for (int j = 0; j < 4; ++j)
        if (((x >> (8 * j)) & 0xFFu) < threshold) w |= u64{1} << (b + j);
    }
  return v;
}

// Random grid with the bits past cols cleared (the engine's invariant).
std::vector<u64> random_grid(std::mt19937& rng, int rows, int cols, int words, double p) {
  std::vector<u64> g = random_bits(rng, static_cast<std::size_t>(rows) * words, p);
  for (int r = 0; r < rows; ++r)
    for (int c = cols; c < 64 * words; ++c) g[static_cast<std::size_t>(r) * words + c / 64] &= ~(u64{1} << (c % 64));
  return g;
}

double random_density(std::mt19937& rng) {
  static const double kDensities[] = {0.0, 0.02, 0.1, 0.3, 0.5, 0.8, 0.97, 1.0};
  return kDensities[std::uniform_int_distribution<int>(0, 7)(rng)];
}

std::vector<u64> with_guard(std::size_t n) { return std::vector<u64>(n + kGuard, kCanary); }

void expect_guard(const std::vector<u64>& v, std::size_t n, const char* what) {
  for (std::size_t i = n; i < v.size(); ++i) ASSERT_EQ(v[i], kCanary) << what << ": wrote past its " << n << " words";
}

// ---------------------------------------------------------------------------
// dilate_forward / dilate_backward.
//
// Contract (bitgrid.hpp), per bit of every word (the kernels are word-wise,
// they do not know cols):
//   forward:  out[r] = OR in[max(0, r-k) .. r]                 for r in [0, rows)
//             overflow[o] = OR in[max(0, rows+o-k) .. rows-1]  for o in [0, k)
//   backward: out[r] = OR in[r .. min(rows-1, r+k)]
//             overflow[o] = OR in[0 .. min(rows-1, k-1-o)]     for o in [0, k)
// The backward overflow's "o = 0 the nearest to the start" is ambiguous about
// the window; the formula above is the virtual row -1-o (window -1-o .. -1-o+k
// clipped), which is how grid_occlusion.cpp uses it: overflow row o of a
// backward link enters the predecessor's row rows-1-o. k may exceed rows: the
// engine clamps k to max_shift_ <= 2 * (longest lane rows) + 1, so shifts
// beyond the lane's own row count are a real case. Overflow holds k rows; a
// null overflow is allowed.
// ---------------------------------------------------------------------------

struct DilateCase {
  int rows, words, k;
  bool with_overflow;
  double p;
};

void check_dilate(const DilateCase& dc, std::mt19937& rng, bool forward) {
  const int rows = dc.rows, words = dc.words, k = dc.k;
  const std::size_t n = static_cast<std::size_t>(rows) * words;
  const std::size_t no = static_cast<std::size_t>(std::max(k, 0)) * words;
  std::vector<u64> in = random_bits(rng, n, dc.p);
  in.resize(n + kGuard, kCanary);  // the kernel must not read these into out
  std::vector<u64> out = with_guard(n), ov = with_guard(no);
  if (forward) kernels::dilate_forward(in.data(), rows, words, k, out.data(), dc.with_overflow ? ov.data() : nullptr);
  else kernels::dilate_backward(in.data(), rows, words, k, out.data(), dc.with_overflow ? ov.data() : nullptr);
  SCOPED_TRACE(testing::Message() << (forward ? "forward" : "backward") << " rows=" << rows << " words=" << words
                                  << " k=" << k << " overflow=" << dc.with_overflow << " p=" << dc.p);
  // Per bit (column c), the windows above evaluated with the nearest set row
  // at or before r (forward) / at or after r (backward), so a case costs
  // O(rows * bits) instead of O(rows * bits * k).
  std::vector<u64> want_out(n, 0), want_ov(no, 0);
  std::vector<int> near(static_cast<std::size_t>(rows));
  for (int c = 0; c < 64 * words; ++c) {
    const u64 m = u64{1} << (c % 64);
    if (forward) {
      int last = -1;  // last set row <= r
      for (int r = 0; r < rows; ++r) {
        if (bit(in, words, r, c)) last = r;
        near[r] = last;
      }
    } else {
      int next = rows;  // first set row >= r
      for (int r = rows - 1; r >= 0; --r) {
        if (bit(in, words, r, c)) next = r;
        near[r] = next;
      }
    }
    for (int r = 0; r < rows; ++r) {
      // forward: some set row in [max(0, r-k), r]; backward: in [r, min(rows-1, r+k)].
      const bool want = forward ? near[r] >= 0 && near[r] >= r - k : near[r] < rows && near[r] <= r + k;
      if (want) want_out[static_cast<std::size_t>(r) * words + c / 64] |= m;
    }
    // The set row nearest the end the overflow passes: the last (forward) or
    // the first (backward) set row of the lane.
    const int edge = rows == 0 ? (forward ? -1 : 0) : near[forward ? rows - 1 : 0];
    for (int o = 0; o < k; ++o) {
      // forward: some set row in [max(0, rows+o-k), rows-1]; backward: in [0, min(rows-1, k-1-o)].
      const bool want = forward ? edge >= 0 && edge >= rows + o - k : edge < rows && edge <= k - 1 - o;
      if (want) want_ov[static_cast<std::size_t>(o) * words + c / 64] |= m;
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    ASSERT_EQ(out[i], want_out[i]) << "out row " << i / words << " word " << i % words << ": differing bits "
                                   << std::hex << (out[i] ^ want_out[i]);
  expect_guard(out, n, "out");
  if (!dc.with_overflow) {
    for (u64 w : ov) ASSERT_EQ(w, kCanary) << "overflow written although null was passed";
    return;
  }
  for (std::size_t i = 0; i < no; ++i)
    ASSERT_EQ(ov[i], want_ov[i]) << "overflow row " << i / words << " word " << i % words << ": differing bits "
                                 << std::hex << (ov[i] ^ want_ov[i]);
  expect_guard(ov, no, "overflow");
}

std::vector<DilateCase> dilate_cases(std::mt19937& rng) {
  std::vector<DilateCase> cases;
  const int kRows[] = {1, 2, 3, 7, 31, 64, 65, 130};
  const int kWords[] = {1, 2, 3, 9};
  for (int rows : kRows)
    for (int words : kWords) {
      // Shifts 0, 1, 2, 3, 63, 64, 65, around the row count and beyond it
      // (up to the engine's cap 2 * rows + 1), and two random ones.
      std::vector<int> ks = {0, 1, 2, 3, 63, 64, 65, rows - 1, rows, rows + 1, 2 * rows + 1};
      ks.push_back(std::uniform_int_distribution<int>(0, 2 * rows + 1)(rng));
      ks.push_back(std::uniform_int_distribution<int>(0, 200)(rng));
      for (int k : ks) {
        if (k < 0) continue;
        cases.push_back({rows, words, k, (cases.size() % 5) != 4, random_density(rng)});
      }
    }
  return cases;
}

TEST(KernelBitgrid, DilateForwardMatchesPerBitWindowOr) {
  std::mt19937 rng(20240601);
  const auto cases = dilate_cases(rng);
  ASSERT_GE(cases.size(), 300u);
  for (const DilateCase& dc : cases) ASSERT_NO_FATAL_FAILURE(check_dilate(dc, rng, true));
}

TEST(KernelBitgrid, DilateBackwardMatchesPerBitWindowOr) {
  std::mt19937 rng(20240602);
  const auto cases = dilate_cases(rng);
  ASSERT_GE(cases.size(), 300u);
  for (const DilateCase& dc : cases) ASSERT_NO_FATAL_FAILURE(check_dilate(dc, rng, false));
}

// A single set bit walks exactly k rows (forward) and the overflow sees it in
// the rows it passes into: the semantics the engine's "never behind, less than
// one row ahead" accounting relies on, written out without a window loop.
TEST(KernelBitgrid, DilateMovesASingleBitExactlyKRows) {
  const int rows = 10, words = 2;
  for (int k : {0, 1, 4, 9, 10, 11, 25}) {
    for (int src = 0; src < rows; ++src) {
      std::vector<u64> in(rows * words, 0), out(rows * words), ovf(std::max(k, 1) * words), ovb(std::max(k, 1) * words);
      in[src * words + 1] = u64{1} << 63;  // column 127
      std::vector<u64> outb(rows * words);
      kernels::dilate_forward(in.data(), rows, words, k, out.data(), ovf.data());
      kernels::dilate_backward(in.data(), rows, words, k, outb.data(), ovb.data());
      for (int r = 0; r < rows; ++r) {
        EXPECT_EQ(out[r * words + 1] != 0, r >= src && r <= src + k) << "k=" << k << " src=" << src << " r=" << r;
        EXPECT_EQ(outb[r * words + 1] != 0, r <= src && r >= src - k) << "k=" << k << " src=" << src << " r=" << r;
        EXPECT_EQ(out[r * words] | outb[r * words], 0u);
      }
      for (int o = 0; o < k; ++o) {
        // Virtual row rows + o (forward) and -1 - o (backward).
        EXPECT_EQ(ovf[o * words + 1] != 0, rows + o - src <= k) << "k=" << k << " src=" << src << " o=" << o;
        EXPECT_EQ(ovb[o * words + 1] != 0, src + 1 + o <= k) << "k=" << k << " src=" << src << " o=" << o;
      }
    }
  }
}

// ---------------------------------------------------------------------------
// spread_lateral(bits, rows, words, cols, k).
//
// Contract (bitgrid.hpp): "OR a k-column spread within each row (both
// directions), cols valid bits": out[r][c] = OR in[r][max(0, c-k) ..
// min(cols-1, c+k)] for c < cols, and every bit past cols zero. Input bits
// past cols are zero (the engine's invariant; the kernel would spread a stray
// bit at column cols into cols-1 before masking, so this is a precondition).
// docs/design.md (Known limits) adds: "spreads only the first 512 columns of
// a row" (the kernel works on at most 8 words): for cols > 512 the columns
// 0..511 spread among themselves only and columns >= 512 keep their bits.
// That limit is tested as documented (SpreadLateralBeyond512ColumnsIsTheDocumentedLimit).
// ---------------------------------------------------------------------------

void check_spread(std::mt19937& rng, int rows, int cols, int words, int k, double p) {
  const std::vector<u64> in = random_grid(rng, rows, cols, words, p);
  const std::size_t n = static_cast<std::size_t>(rows) * words;
  std::vector<u64> g = in;
  g.resize(n + kGuard, kCanary);
  kernels::spread_lateral(g.data(), rows, words, cols, k);
  SCOPED_TRACE(testing::Message() << "rows=" << rows << " cols=" << cols << " words=" << words << " k=" << k
                                  << " p=" << p);
  const int spread_cols = std::min(cols, 512);  // docs/design.md: only the first 512 columns spread
  const int kk = std::max(k, 0);
  std::vector<int> prefix(static_cast<std::size_t>(spread_cols) + 1);  // set bits in columns [0, c)
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < spread_cols; ++c) prefix[c + 1] = prefix[c] + bit(in, words, r, c);
    for (int c = 0; c < 64 * words; ++c) {
      bool want = false;
      if (c < spread_cols) {  // some set bit in [max(0, c-k), min(spread_cols-1, c+k)]
        const int lo = std::max(0, c - kk), hi = std::min(spread_cols - 1, c + kk);
        want = prefix[hi + 1] - prefix[lo] > 0;
      } else if (c < cols) {
        want = bit(in, words, r, c);
      }
      ASSERT_EQ(bit(g, words, r, c), want) << "row " << r << " col " << c;
    }
  }
  expect_guard(g, n, "bits");
}

TEST(KernelBitgrid, SpreadLateralMatchesPerBitNeighbourhoodOr) {
  std::mt19937 rng(20240603);
  const int kCols[] = {1, 2, 5, 63, 64, 65, 127, 128, 129, 200, 511, 512};
  const int kRows[] = {1, 3, 17};
  int cases = 0;
  for (int cols : kCols)
    for (int rows : kRows) {
      std::vector<int> ks = {0, 1, 2, 63, 64, 65, cols - 1, cols, cols + 5};
      ks.push_back(std::uniform_int_distribution<int>(1, 700)(rng));
      for (int k : ks) {
        if (k < 0) continue;
        // Mostly the engine's words = ceil(cols / 64); sometimes a spare word
        // (the kernel clears the words past cols).
        const int words = words_for(cols) + ((cases % 7 == 6 && words_for(cols) < 8) ? 1 : 0);
        // Sparse grids make the spread visible; dense ones check saturation.
        const double p = (cases % 3 == 0) ? random_density(rng) : 0.02;
        ASSERT_NO_FATAL_FAILURE(check_spread(rng, rows, cols, words, k, p));
        ++cases;
      }
    }
  EXPECT_GE(cases, 300);
}

// design.md, Known limits: "Lateral spread ... spreads only the first 512
// columns of a row". EngineConfig::max_columns defaults to 512, but it is a
// budget a user can raise; then columns >= 512 get no lateral spread (and
// nothing crosses column 511 | 512). This pins the documented behaviour.
TEST(KernelBitgrid, SpreadLateralBeyond512ColumnsIsTheDocumentedLimit) {
  std::mt19937 rng(20240604);
  for (int cols : {513, 575, 576, 577, 700, 1100})
    for (int k : {1, 3, 64, 65})
      for (int rows : {1, 4}) ASSERT_NO_FATAL_FAILURE(check_spread(rng, rows, cols, words_for(cols), k, 0.01));
}

// ---------------------------------------------------------------------------
// and_not_and(a, b, valid, n): a = a & ~b & valid, word by word (all 64 bits
// of each of the n words; n may be 0).
// ---------------------------------------------------------------------------
TEST(KernelBitgrid, AndNotAndMatchesPerBit) {
  std::mt19937 rng(20240605);
  int cases = 0;
  for (int it = 0; it < 300; ++it) {
    const std::size_t n =
        it < 4 ? static_cast<std::size_t>(it) : std::uniform_int_distribution<std::size_t>(0, 70)(rng);
    const std::vector<u64> a0 = random_bits(rng, n, random_density(rng)), b = random_bits(rng, n, random_density(rng)),
                           valid = random_bits(rng, n, random_density(rng));
    std::vector<u64> a = a0;
    a.resize(n + kGuard, kCanary);
    kernels::and_not_and(a.data(), b.data(), valid.data(), n);
    for (std::size_t w = 0; w < n; ++w) {
      u64 want = 0;
      for (int i = 0; i < 64; ++i)
        if (((a0[w] >> i) & 1u) && !((b[w] >> i) & 1u) && ((valid[w] >> i) & 1u)) want |= u64{1} << i;
      ASSERT_EQ(a[w], want) << "case " << it << " word " << w;
    }
    expect_guard(a, n, "a");
    ++cases;
  }
  EXPECT_EQ(cases, 300);
}

// ---------------------------------------------------------------------------
// weighted_sum / weighted_sum_and.
//
// Contract (bitgrid.hpp): the sum of weight[r * cols + c] over the set bits
// (of a & b for _and), except that a row whose first cols bits are all set
// (in a and in b for _and) contributes row_total[r] instead, when row_total is
// not null. Bits past cols are zero (precondition: the kernel would read the
// weight of the next row for them). The summation order is not specified
// beyond that substitution, so:
//  - general float weights: within the rigorous bound of recursive summation,
//    |error| <= (terms + 1) * DBL_EPSILON * sum |terms|, against a per-cell
//    long double loop;
//  - weights and row totals that are multiples of 2^-10 below 2^4: every
//    partial sum is exact in double whatever the order, so the kernel must
//    match the reference exactly; with deliberately "wrong" row totals this
//    also proves which rows took the row_total path.
// ---------------------------------------------------------------------------

struct SumRef {
  long double sum = 0, abs = 0;
  int terms = 0;
};

SumRef reference_sum(const std::vector<u64>& a, const std::vector<u64>* b, const std::vector<float>& weight, int rows,
                     int cols, int words, const double* row_total) {
  SumRef s;
  for (int r = 0; r < rows; ++r) {
    bool full = true;
    for (int c = 0; c < cols; ++c) full = full && bit(a, words, r, c) && (!b || bit(*b, words, r, c));
    if (row_total && full) {
      s.sum += row_total[r];
      s.abs += std::fabs(row_total[r]);
      ++s.terms;
      continue;
    }
    for (int c = 0; c < cols; ++c)
      if (bit(a, words, r, c) && (!b || bit(*b, words, r, c))) {
        const float w = weight[static_cast<std::size_t>(r) * cols + c];
        s.sum += w;
        s.abs += std::fabs(w);
        ++s.terms;
      }
  }
  return s;
}

enum class Weights { kGeneral, kDyadic };

struct SumStats {
  int cases = 0, row_total_rows = 0;
};

void check_sums(std::mt19937& rng, int rows, int cols, Weights kind, int rt_mode, SumStats& st) {
  const int words = words_for(cols);
  const std::size_t cells = static_cast<std::size_t>(rows) * cols;
  std::vector<float> weight(cells);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (float& w : weight) {
    if (kind == Weights::kDyadic) {
      w = static_cast<float>(std::uniform_int_distribution<int>(0, 16383)(rng)) / 1024.0f;  // [0, 16), step 2^-10
    } else {
      // Magnitudes over 9 decades (2^-20 .. 2^10), some zero (invalid cells)
      // and some negative.
      const double m = std::ldexp(1.0 + u01(rng), std::uniform_int_distribution<int>(-20, 9)(rng));
      w = u01(rng) < 0.1 ? 0.0f : static_cast<float>(u01(rng) < 0.15 ? -m : m);
    }
  }
  // Row totals: absent (rt_mode 0), the rows' double sums as the engine
  // computes them (1), or arbitrary values that differ from the rows' sums (2).
  std::vector<double> row_total(static_cast<std::size_t>(rows), 0.0);
  for (int r = 0; r < rows; ++r) {
    if (rt_mode == 1) {
      for (int c = 0; c < cols; ++c) row_total[r] += weight[static_cast<std::size_t>(r) * cols + c];
    } else if (rt_mode == 2) {
      row_total[r] = 1000.0 + r + (kind == Weights::kDyadic ? 0.5 : u01(rng));
    }
  }
  const double* rt = rt_mode == 0 ? nullptr : row_total.data();
  // Densities per row, so some rows are full, some full but one bit, some empty.
  std::vector<u64> a = random_grid(rng, rows, cols, words, random_density(rng));
  std::vector<u64> b = random_grid(rng, rows, cols, words, random_density(rng));
  for (int r = 0; r < rows; ++r) {
    const int mode = std::uniform_int_distribution<int>(0, 5)(rng);
    for (int c = 0; c < cols; ++c) {
      u64& wa = a[static_cast<std::size_t>(r) * words + c / 64];
      u64& wb = b[static_cast<std::size_t>(r) * words + c / 64];
      const u64 m = u64{1} << (c % 64);
      if (mode == 0 || mode == 1) wa |= m;  // a full
      if (mode == 0 || mode == 2) wb |= m;  // b full
    }
    if (mode == 3 && cols > 0) {  // both full but one bit of a
      for (int c = 0; c < cols; ++c) {
        a[static_cast<std::size_t>(r) * words + c / 64] |= u64{1} << (c % 64);
        b[static_cast<std::size_t>(r) * words + c / 64] |= u64{1} << (c % 64);
      }
      const int c = std::uniform_int_distribution<int>(0, cols - 1)(rng);
      a[static_cast<std::size_t>(r) * words + c / 64] &= ~(u64{1} << (c % 64));
    }
  }
  SCOPED_TRACE(testing::Message() << "rows=" << rows << " cols=" << cols << " dyadic=" << (kind == Weights::kDyadic)
                                  << " row_total mode=" << rt_mode);
  const double got1 = kernels::weighted_sum(a.data(), weight.data(), rows, cols, words, rt);
  const double got2 = kernels::weighted_sum_and(a.data(), b.data(), weight.data(), rows, cols, words, rt);
  const SumRef want1 = reference_sum(a, nullptr, weight, rows, cols, words, rt);
  const SumRef want2 = reference_sum(a, &b, weight, rows, cols, words, rt);
  if (kind == Weights::kDyadic) {
    ASSERT_EQ(got1, static_cast<double>(want1.sum));
    ASSERT_EQ(got2, static_cast<double>(want2.sum));
  } else {
    const long double tol1 = (want1.terms + 1) * static_cast<long double>(DBL_EPSILON) * want1.abs;
    const long double tol2 = (want2.terms + 1) * static_cast<long double>(DBL_EPSILON) * want2.abs;
    ASSERT_LE(std::fabs(static_cast<long double>(got1) - want1.sum), tol1);
    ASSERT_LE(std::fabs(static_cast<long double>(got2) - want2.sum), tol2);
  }
  // Same input, same result (the engine's determinism rests on it).
  ASSERT_EQ(got1, kernels::weighted_sum(a.data(), weight.data(), rows, cols, words, rt));
  ++st.cases;
  if (rt)
    for (int r = 0; r < rows; ++r) {
      bool full = true;
      for (int c = 0; c < cols; ++c) full = full && bit(a, words, r, c);
      st.row_total_rows += full;
    }
}

TEST(KernelBitgrid, WeightedSumsMatchPerCellLoop) {
  std::mt19937 rng(20240606);
  const int kCols[] = {1, 2, 7, 63, 64, 65, 127, 128, 129, 200, 512, 700};
  const int kRows[] = {1, 2, 5, 33};
  SumStats st;
  for (int cols : kCols)
    for (int rows : kRows)
      for (int rt_mode = 0; rt_mode < 3; ++rt_mode)
        for (Weights kind : {Weights::kGeneral, Weights::kDyadic})
          ASSERT_NO_FATAL_FAILURE(check_sums(rng, rows, cols, kind, rt_mode, st));
  // Extra random shapes.
  for (int it = 0; it < 150; ++it) {
    const int rows = std::uniform_int_distribution<int>(1, 40)(rng),
              cols = std::uniform_int_distribution<int>(1, 300)(rng);
    ASSERT_NO_FATAL_FAILURE(check_sums(rng, rows, cols, it % 2 ? Weights::kDyadic : Weights::kGeneral, it % 3, st));
  }
  EXPECT_GE(st.cases, 400);
  EXPECT_GT(st.row_total_rows, 100);  // the row_total path was exercised
}

// The row_total shortcut is all-or-nothing per row: a full row costs exactly
// row_total[r], a row missing its last column (tail bit, or bit 63 / bit 0 of
// a word) is summed per bit.
TEST(KernelBitgrid, WeightedSumRowTotalOnlyForFullRows) {
  for (int cols : {1, 63, 64, 65, 128, 130}) {
    const int words = words_for(cols);
    std::vector<float> weight(2 * cols, 0.25f);
    const double rt[2] = {100.0, 200.0};
    std::vector<u64> bits(2 * words, 0);
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < cols; ++c) bits[r * words + c / 64] |= u64{1} << (c % 64);
    EXPECT_EQ(kernels::weighted_sum(bits.data(), weight.data(), 2, cols, words, rt), 300.0) << cols;
    EXPECT_EQ(kernels::weighted_sum(bits.data(), weight.data(), 2, cols, words, nullptr), 0.5 * cols) << cols;
    EXPECT_EQ(kernels::weighted_sum_and(bits.data(), bits.data(), weight.data(), 2, cols, words, rt), 300.0) << cols;
    for (int drop : {0, cols - 1, std::min(cols - 1, 63), std::min(cols - 1, 64)}) {
      std::vector<u64> b2 = bits;
      b2[words + drop / 64] &= ~(u64{1} << (drop % 64));
      EXPECT_EQ(kernels::weighted_sum(b2.data(), weight.data(), 2, cols, words, rt), 100.0 + 0.25 * (cols - 1))
          << cols << " drop " << drop;
      EXPECT_EQ(kernels::weighted_sum_and(bits.data(), b2.data(), weight.data(), 2, cols, words, rt),
                100.0 + 0.25 * (cols - 1))
          << cols << " drop " << drop;
      EXPECT_EQ(kernels::weighted_sum_and(b2.data(), bits.data(), weight.data(), 2, cols, words, rt),
                100.0 + 0.25 * (cols - 1))
          << cols << " drop " << drop;
    }
  }
}

}  // namespace
}  // namespace umbra
