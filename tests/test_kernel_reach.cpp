// kernels/reach.hpp against brute force: stencil rows, lateral passes, join
// pairs, the floor and the end-of-step row.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "umbra/kernels/reach.hpp"

namespace umbra::kernels {
namespace {

std::vector<float> random_row(std::mt19937& rng, int cols) {
  std::uniform_real_distribution<float> U(-1.0f, 0.3f);
  std::vector<float> v(static_cast<std::size_t>(cols));
  for (float& x : v) x = U(rng) < -0.6f ? kNoReach : U(rng);
  return v;
}

TEST(KernelReach, AlongRowIsTheBestOverAllColumnsLessTheirDistance) {
  std::mt19937 rng(1);
  for (int cols : {1, 2, 3, 7, 16, 33, 64, 100}) {
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<float> v = random_row(rng, cols), scratch(static_cast<std::size_t>(cols));
      const float step = 0.05f + 0.1f * static_cast<float>(trial % 5);
      std::vector<float> expect(v.size(), kNoReach);
      for (int c = 0; c < cols; ++c)
        for (int j = 0; j < cols; ++j) expect[c] = std::max(expect[c], v[j] - std::abs(c - j) * step);
      bool should_rise = false;
      for (int c = 0; c < cols; ++c) should_rise |= expect[c] > v[c];
      const bool rose = reach_along_row(v.data(), cols, step, scratch.data());
      EXPECT_EQ(rose, should_rise);
      for (int c = 0; c < cols; ++c) {
        if (expect[c] == kNoReach) EXPECT_EQ(v[c], kNoReach);
        else EXPECT_NEAR(v[c], expect[c], 1e-5f) << "cols " << cols << " c " << c;
      }
    }
  }
}

TEST(KernelReach, FromRowTakesTheShiftedSourceLessItsAffineCost) {
  std::mt19937 rng(2);
  for (int offset : {-2, -1, 0, 1, 2}) {
    const int cols = 19;
    std::vector<float> src = random_row(rng, cols), dst = random_row(rng, cols), expect = dst;
    const float a = 0.02f, b = 0.001f;
    for (int c = 0; c < cols; ++c)
      if (c + offset >= 0 && c + offset < cols) expect[c] = std::max(expect[c], src[c + offset] - (a + b * c));
    reach_from_row(src.data(), dst.data(), cols, offset, a, b);
    for (int c = 0; c < cols; ++c) EXPECT_EQ(dst[c], expect[c]) << offset << " " << c;
  }
}

TEST(KernelReach, PairsRaiseOnlyWhereTheyGainAndSayWhether) {
  std::vector<float> src{0.1f, kNoReach, -0.2f}, dst{kNoReach, 0.0f};
  const std::int32_t from[] = {0, 1, 2}, to[] = {1, 0, 0};
  const float cost[] = {0.2f, 0.0f, 0.05f};
  EXPECT_TRUE(reach_pairs(src.data(), dst.data(), from, to, cost, 3));
  EXPECT_FLOAT_EQ(dst[0], -0.25f);
  EXPECT_FLOAT_EQ(dst[1], 0.0f);  // 0.1 - 0.2 is lower
  EXPECT_FALSE(reach_pairs(src.data(), dst.data(), from, to, cost, 3));
}

TEST(KernelReach, FloorDropsLowBudgetsAndClassifiesTheRow) {
  std::vector<float> v{0.1f, -0.5f, 0.1f};
  EXPECT_EQ(reach_floor(v.data(), 3, -0.4f, 0.1f), RowKind::mixed);
  EXPECT_EQ(v[1], kNoReach);
  std::vector<float> full{0.1f, 0.1f};
  EXPECT_EQ(reach_floor(full.data(), 2, -0.4f, 0.1f), RowKind::full);
  std::vector<float> none{-1.0f, kNoReach};
  EXPECT_EQ(reach_floor(none.data(), 2, -0.4f, 0.1f), RowKind::none);
}

TEST(KernelReach, FinishCapsDropsSeenCellsAndMarksNearlyReachedOnes) {
  // 70 columns: the bits cross a word.
  const int cols = 70;
  std::vector<float> v(cols, 0.3f);
  v[1] = -0.05f;  // within the margin: occluded
  v[2] = -0.2f;   // beyond it: kept, not occluded
  v[65] = kNoReach;
  std::uint64_t valid[2] = {~0ull, ~0ull}, visible[2] = {0, 0}, occ[2] = {0, 0};
  visible[0] |= 1ull << 3;
  valid[1] &= ~(1ull << (66 - 64));
  EXPECT_EQ(reach_finish_row(v.data(), valid, visible, cols, 0.1f, occ), RowKind::mixed);
  EXPECT_EQ(v[0], 0.0f);  // capped
  EXPECT_TRUE(occ[0] & 1ull);
  EXPECT_TRUE(occ[0] & (1ull << 1));
  EXPECT_FALSE(occ[0] & (1ull << 2));
  EXPECT_EQ(v[2], -0.2f);
  EXPECT_EQ(v[3], kNoReach);  // seen
  EXPECT_FALSE(occ[0] & (1ull << 3));
  EXPECT_FALSE(occ[1] & (1ull << 1));  // column 65: nothing reaches it
  EXPECT_FALSE(occ[1] & (1ull << 2));  // column 66: not valid
  EXPECT_TRUE(occ[1] & (1ull << 3));
  std::vector<float> all(cols, 0.5f);
  std::uint64_t none_seen[2] = {0, 0};
  EXPECT_EQ(reach_finish_row(all.data(), valid, none_seen, cols, 0.1f, occ), RowKind::full);
}

// The fused row (reach_row) against the plain calls in their order, bit for
// bit, on random rows of many widths (the register path from 8 to 32
// columns, every count of cells in its last vector, and the memory path
// below and above it), with missing stencil rows, zero and infinite costs,
// and both a positive and no add; the engine's chamfer stencil and others.
TEST(KernelReach, FusedRowIsTheSameBitsAsThePlainCalls) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> U(0.0f, 0.2f);
  constexpr int kSources = 7;
  const int offsets[kSources] = {-2, -1, 0, 1, 2, -1, 1};
  for (int cols : {1, 2, 3, 5, 7, 8, 9, 10, 11, 15, 16, 17, 23, 24, 25, 31, 32, 33, 40, 64, 70}) {
    for (int trial = 0; trial < 200; ++trial) {
      std::vector<std::vector<float>> src;
      const float* rows[kSources];
      float cost[2 * kSources];
      // Odd trials: the engine's chamfer stencil (five steps from one row, two
      // from another, every row present: the unrolled path); even trials:
      // a row per step, some missing.
      const bool chamfer = trial % 2 == 1;
      for (int s = 0; s < kSources; ++s) {
        if (!chamfer || s == 0 || s == 5) src.push_back(random_row(rng, cols));
        rows[s] = chamfer ? src.back().data() : trial % 5 == s ? nullptr : src.back().data();
        cost[2 * s] = trial % 17 == 3 ? 0.0f : U(rng);
        cost[2 * s + 1] = trial % 3 == 0 ? 0.0f : 0.01f * U(rng);
      }
      if (trial % 29 == 5) cost[0] = std::numeric_limits<float>::infinity();
      const float lateral = trial % 13 == 0 ? 0.0f : U(rng), add = trial % 4 == 0 ? 0.0f : 0.1f;
      const float floor = -0.4f, top = 0.1f;
      std::vector<float> plain = random_row(rng, cols), fused = plain, scratch(2 * static_cast<std::size_t>(cols));
      if (add > 0)
        for (float& x : plain) x += add;
      bool rose = false;
      for (int s = 0; s < kSources; ++s)
        if (rows[s] != nullptr)
          rose |= reach_from_row(rows[s], plain.data(), cols, offsets[s], cost[2 * s], cost[2 * s + 1]);
      rose |= reach_along_row(plain.data(), cols, lateral, scratch.data());
      const RowKind kind = reach_floor(plain.data(), cols, floor, top);
      const ReachSources in{rows, offsets, cost, kSources, lateral};
      const ReachRow out = reach_row(fused.data(), in, cols, add, floor, top, scratch.data());
      EXPECT_EQ(out.rose, rose) << "cols " << cols << " trial " << trial;
      EXPECT_EQ(out.kind, kind) << "cols " << cols << " trial " << trial;
      EXPECT_EQ(std::memcmp(plain.data(), fused.data(), plain.size() * sizeof(float)), 0)
          << "cols " << cols << " trial " << trial;
    }
  }
}

// The sweep's control as the engine ran it before reach_sweep (one
// reach_row call per redone row, sources from memory): the reference.
void sweep_by_rows(const ReachSweep& s, float* scratch) {
  constexpr auto kEmpty = static_cast<std::uint8_t>(RowKind::none), kFull = static_cast<std::uint8_t>(RowKind::full);
  const int offsets[kChamferSteps] = {-2, -1, 0, 1, 2, -1, 1};
  bool rose1 = s.from_entry, rose2 = false;
  for (int n = 0; n < s.visit; ++n) {
    const int r = s.dir > 0 ? n : s.rows - 1 - n;
    float* row = s.lane + static_cast<std::size_t>(r) * s.cols;
    const bool full = s.kind[r] == kFull;
    const bool quiet = s.from_entry ? full || (n > 0 && !rose1 && !rose2)
                                    : full || (s.kind[r] == kEmpty && (n < 1 || s.kind[r - s.dir] == kEmpty) &&
                                               (n < 2 || s.kind[r - 2 * s.dir] == kEmpty));
    if (quiet) {
      if (full && (s.add_s > 0 || s.stale))
        for (int c = 0; c < s.cols; ++c) row[c] = s.top_s;
      if (s.from_entry && !full && n > 0) break;
      rose2 = rose1;
      rose1 = false;
      continue;
    }
    const float* src[kChamferSteps];
    for (int k = 0; k < kChamferSteps; ++k) {
      const int sr = r - kChamferStencil[k][0] * s.dir;
      src[k] = sr < 0 || sr >= s.rows ? nullptr : s.lane + static_cast<std::size_t>(sr) * s.cols;
    }
    const float* cost = s.cost + r * s.cost_stride;
    const ReachSources in{src, offsets, cost, kChamferSteps, cost[2 * kChamferSteps]};
    const ReachRow out = reach_row(row, in, s.cols, s.add_s, s.floor_s, s.top_s, scratch);
    s.kind[r] = static_cast<std::uint8_t>(out.kind);
    rose2 = rose1;
    rose1 = out.rose || n == 0;
  }
}

// A random sweep over a lane of `cols` columns that keeps reach_sweep's
// preconditions: random budgets, kinds and per-row costs, both directions,
// whole sweeps and sweeps from the entry (whose empty-marked rows may hold
// budgets: raised by a join), with and without an add, stale full rows,
// one row only; `trial` picks the variant.
struct RandomSweep {
  std::vector<float> lane, cost;
  std::vector<std::uint8_t> kind;
  ReachSweep s{};
  RandomSweep(std::mt19937& rng, int cols, int trial) {
    std::uniform_real_distribution<float> U(0.0f, 0.2f);
    std::uniform_int_distribution<int> K(0, 2);
    const int rows = 1 + trial % 9 * 3;
    for (int r = 0; r < rows; ++r) {
      const std::vector<float> row = random_row(rng, cols);
      lane.insert(lane.end(), row.begin(), row.end());
    }
    kind.resize(static_cast<std::size_t>(rows));
    for (auto& k : kind) k = static_cast<std::uint8_t>(trial % 7 == 0 ? 2 : K(rng));  // 2: every row mixed
    const bool from_entry = trial % 3 == 1, stale = trial % 5 == 2;
    const float add = trial % 4 == 0 ? 0.0f : 0.1f, top = 0.1f;
    for (int r = 0; r < rows; ++r) {  // the preconditions: full rows hold top, empty ones kNoReach
      const auto k = static_cast<RowKind>(kind[static_cast<std::size_t>(r)]);
      auto row = lane.begin() + static_cast<std::ptrdiff_t>(r) * cols;
      if (k == RowKind::full && add == 0 && !stale) std::fill_n(row, cols, top);
      if (k == RowKind::none && !from_entry) std::fill_n(row, cols, kNoReach);
    }
    cost.resize(static_cast<std::size_t>(rows) * kChamferCoefficients);
    for (std::size_t i = 0; i < cost.size(); ++i)
      cost[i] = i % kChamferCoefficients % 2 == 1 && i % kChamferCoefficients < 14 ? 0.01f * U(rng) : U(rng);
    if (trial % 23 == 4) cost[0] = std::numeric_limits<float>::infinity();
    s.cost_stride = kChamferCoefficients;
    s.rows = rows;
    s.cols = cols;
    s.dir = trial % 2 == 0 ? 1 : -1;
    s.visit = trial % 11 == 3 ? 1 : rows;
    s.from_entry = from_entry;
    s.stale = stale;
    s.add_s = add;
    s.floor_s = -0.4f;
    s.top_s = top;
  }
  // The sweep on this object's arrays (or on a copy's: copies share nothing).
  ReachSweep on() {
    ReachSweep out = s;
    out.lane = lane.data(), out.kind = kind.data(), out.cost = cost.data();
    return out;
  }
};

// reach_sweep (rows in registers from 8 to 32 columns, from memory below
// and above) against the reference, bit for bit and kind for kind, on
// RandomSweep's variants.
TEST(KernelReach, SweepIsTheSameBitsAsRowByRow) {
  std::mt19937 rng(21);
  for (int cols : {1, 5, 8, 9, 12, 16, 17, 24, 25, 32, 33, 40}) {
    for (int trial = 0; trial < 120; ++trial) {
      RandomSweep sweep(rng, cols, trial), expect = sweep;
      std::vector<float> scratch(2 * static_cast<std::size_t>(cols));
      sweep_by_rows(expect.on(), scratch.data());
      reach_sweep(sweep.on(), scratch.data());
      EXPECT_EQ(sweep.kind, expect.kind) << "cols " << cols << " trial " << trial;
      EXPECT_EQ(std::memcmp(sweep.lane.data(), expect.lane.data(), sweep.lane.size() * sizeof(float)), 0)
          << "cols " << cols << " trial " << trial;
    }
  }
}

// reach_sweep_pair against reach_sweep on each lane alone, bit for bit and
// kind for kind: lanes of different widths (both in one register, one or
// neither), lengths, directions and kinds of sweep, so that one lane's
// sweep ends before the other's.
TEST(KernelReach, PairOfSweepsIsTheSameBitsAsEachAlone) {
  std::mt19937 rng(22);
  const int widths[] = {5, 9, 12, 16, 17, 24};
  for (int wa : widths)
    for (int wb : widths)
      for (int trial = 0; trial < 40; ++trial) {
        RandomSweep a(rng, wa, trial), b(rng, wb, trial * 7 + 3), alone_a = a, alone_b = b;
        std::vector<float> sa(2 * static_cast<std::size_t>(wa)), sb(2 * static_cast<std::size_t>(wb));
        reach_sweep(alone_a.on(), sa.data());
        reach_sweep(alone_b.on(), sb.data());
        reach_sweep_pair(a.on(), b.on(), sa.data(), sb.data());
        const std::string at =
            "widths " + std::to_string(wa) + ", " + std::to_string(wb) + " trial " + std::to_string(trial);
        EXPECT_EQ(a.kind, alone_a.kind) << at;
        EXPECT_EQ(b.kind, alone_b.kind) << at;
        EXPECT_EQ(std::memcmp(a.lane.data(), alone_a.lane.data(), a.lane.size() * sizeof(float)), 0) << at;
        EXPECT_EQ(std::memcmp(b.lane.data(), alone_b.lane.data(), b.lane.size() * sizeof(float)), 0) << at;
      }
}

// reach_fill_row against the plain loop: every cell of the row set, the
// cells just before and after it (guards) untouched, on every width up to
// five vectors.
TEST(KernelReach, FillRowSetsTheRowAndNothingElse) {
  constexpr float kGuard = -7.0f, kValue = 0.25f;
  for (int cols = 0; cols <= 40; ++cols) {
    std::vector<float> v(static_cast<std::size_t>(cols) + 2, kGuard);
    reach_fill_row(v.data() + 1, cols, kValue);
    EXPECT_EQ(v.front(), kGuard) << cols;
    EXPECT_EQ(v.back(), kGuard) << cols;
    for (int c = 0; c < cols; ++c) EXPECT_EQ(v[static_cast<std::size_t>(c) + 1], kValue) << cols << " " << c;
  }
}

// reach_finish_row (in registers from 8 to 32 columns, by whole vectors
// beyond) against the rule cell by cell.
TEST(KernelReach, FinishRowIsTheCellRuleOnRandomRows) {
  std::mt19937_64 rng(11);
  std::mt19937 frng(12);
  for (int cols : {1, 5, 8, 9, 15, 16, 17, 24, 25, 31, 32, 33, 63, 64, 65, 70, 130}) {
    for (int trial = 0; trial < 100; ++trial) {
      const int words = (cols + 63) / 64;
      std::vector<float> v = random_row(frng, cols);
      if (trial % 3 == 0) v[0] = -0.0f;
      std::vector<std::uint64_t> valid(words), visible(words), occ(words, ~0ull), expect_occ(words, 0);
      for (int w = 0; w < words; ++w) valid[w] = rng(), visible[w] = trial % 4 == 0 ? 0 : rng() & rng();
      std::vector<float> expect = v;
      bool any = false, all_top = true;
      for (int c = 0; c < cols; ++c) {
        const bool seen = (visible[c / 64] >> (c % 64)) & 1u, ok = (valid[c / 64] >> (c % 64)) & 1u;
        expect[c] = seen ? kNoReach : std::min(expect[c], 0.0f);
        if (expect[c] >= -0.1f && ok) expect_occ[c / 64] |= 1ull << (c % 64);
        any |= expect[c] != kNoReach;
        all_top &= expect[c] >= 0.0f;
      }
      const RowKind kind = all_top ? RowKind::full : any ? RowKind::mixed : RowKind::none;
      EXPECT_EQ(reach_finish_row(v.data(), valid.data(), visible.data(), cols, 0.1f, occ.data()), kind);
      EXPECT_EQ(std::memcmp(v.data(), expect.data(), v.size() * sizeof(float)), 0) << cols << " " << trial;
      EXPECT_EQ(occ, expect_occ) << cols << " " << trial;
    }
  }
}

}  // namespace
}  // namespace umbra::kernels
