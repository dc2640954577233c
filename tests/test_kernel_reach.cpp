// kernels/reach.hpp against brute force: stencil rows, lateral passes, join
// pairs, the floor and the end-of-step row.
#include <cmath>
#include <random>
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

}  // namespace
}  // namespace umbra::kernels
