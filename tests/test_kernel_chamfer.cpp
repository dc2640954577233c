// The disc model's per-row cost kernels (kernels/include/umbra/kernels/chamfer.hpp)
// against brute force written here from their contracts: gap keys against
// the directions sorted by atan2, the affine excess against a scalar loop.
// Grids: regular, sheared, bent (as lanes on a curve) and jittered, fixed
// seeds: deterministic.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "umbra/kernels/chamfer.hpp"

namespace umbra {
namespace {

struct Grid {
  int rows, cols;
  std::vector<float> x, y;  // row-major cell centres
};

// Cells of a lane `cols` wide along an arc of curvature kappa (0: straight),
// rows ds apart, columns w apart, each centre moved by up to `jitter`.
Grid lane(int rows, int cols, double ds, double w, double kappa, double shear, double jitter, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  Grid g{rows, cols, {}, {}};
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const double d = (c - 0.5 * (cols - 1)) * w, s = r * ds + shear * d;
      double px = s, py = d;
      if (kappa != 0) {  // centre line on a circle of radius 1/kappa; d off it towards the centre
        const double th = s * kappa, rad = 1.0 / kappa - d;
        px = rad * std::sin(th);
        py = 1.0 / kappa - rad * std::cos(th);
      }
      g.x.push_back(static_cast<float>(px + u(rng)));
      g.y.push_back(static_cast<float>(py + u(rng)));
    }
  return g;
}

// The contract's key by brute force: directions sorted by atan2 angle from
// the straight step, then the largest 1 - cos between neighbours. NaN when
// a direction is zero.
double brute_key(const Grid& g, int r, int c) {
  auto at = [&](int rr, int cc) { return static_cast<std::size_t>(rr) * g.cols + cc; };
  const std::size_t b = at(r, c);
  std::vector<std::pair<double, std::pair<double, double>>> dirs;
  const double rx = static_cast<double>(g.x[b]) - g.x[at(r - 1, c)],
               ry = static_cast<double>(g.y[b]) - g.y[at(r - 1, c)];
  for (const auto& s : kernels::kGapSources) {
    const std::size_t a = at(r - s[0], c + s[1]);
    const double vx = static_cast<double>(g.x[b]) - g.x[a], vy = static_cast<double>(g.y[b]) - g.y[a];
    if (vx == 0 && vy == 0) return std::numeric_limits<double>::quiet_NaN();
    dirs.push_back({std::atan2(rx * vy - ry * vx, rx * vx + ry * vy), {vx, vy}});
  }
  std::sort(dirs.begin(), dirs.end());
  double key = 0;
  for (std::size_t k = 1; k < dirs.size(); ++k) {
    const auto [ax, ay] = dirs[k - 1].second;
    const auto [bx, by] = dirs[k].second;
    key = std::max(key, 1.0 - (ax * bx + ay * by) / (std::hypot(ax, ay) * std::hypot(bx, by)));
  }
  return key;
}

std::vector<double> keys_of(const Grid& g, int r) {
  std::vector<double> key(static_cast<std::size_t>(g.cols), -1.0);
  kernels::gap_keys(g.x.data(), g.y.data(), g.cols, r, 2, g.cols - 2, key.data());
  return key;
}

TEST(KernelChamfer, GapKeysAreTheSortedDirectionsWidestGap) {
  const Grid grids[] = {lane(12, 14, 0.25, 0.25, 0, 0, 0, 1),       lane(12, 9, 0.3, 0.2, 0, 0.4, 0, 2),
                        lane(12, 16, 0.25, 0.26, 0.14, 0, 0, 3),    lane(12, 12, 0.25, 0.25, -0.2, 0.1, 0, 4),
                        lane(12, 20, 0.25, 0.25, 0.05, 0, 0.03, 5), lane(12, 5, 0.5, 0.1, 0, 0, 0.01, 6)};
  int keyed = 0;
  for (const Grid& g : grids)
    for (int r = 2; r < g.rows; ++r) {
      const std::vector<double> key = keys_of(g, r);
      EXPECT_EQ(key[0], -1.0) << "column 0 is outside [c_begin, c_end): untouched";
      EXPECT_EQ(key[static_cast<std::size_t>(g.cols) - 1], -1.0);
      for (int c = 2; c < g.cols - 2; ++c) {
        const double k = key[static_cast<std::size_t>(c)];
        if (k == std::numeric_limits<double>::infinity()) continue;  // no key: the exact test decides
        ++keyed;
        EXPECT_NEAR(k, brute_key(g, r, c), 1e-12)
            << "rows " << g.rows << " cols " << g.cols << " r " << r << " c " << c;
      }
    }
  // Lanes without jitter keep their directions in the given order: keyed.
  EXPECT_GT(keyed, 0);
  for (int i = 0; i < 4; ++i)
    for (int r = 2; r < grids[i].rows; ++r) {
      const std::vector<double> key = keys_of(grids[i], r);
      for (int c = 2; c < grids[i].cols - 2; ++c) EXPECT_LT(key[static_cast<std::size_t>(c)], 1.0) << i << " " << r;
    }
}

TEST(KernelChamfer, GapKeysRefuseDirectionsOutOfOrderOrZero) {
  Grid g = lane(6, 8, 0.25, 0.25, 0, 0, 0, 7);
  auto idx = [&](int r, int c) { return static_cast<std::size_t>(r) * g.cols + c; };
  // Cell (4, 3)'s source at (3, 5) moved past the one at (3, 4): out of order.
  g.x[idx(3, 5)] = g.x[idx(4, 3)] - 0.25f;
  g.y[idx(3, 5)] = g.y[idx(4, 3)] - 0.1f;
  // Cell (4, 5)'s lateral neighbour on top of it: a zero direction.
  g.x[idx(4, 6)] = g.x[idx(4, 5)];
  g.y[idx(4, 6)] = g.y[idx(4, 5)];
  const std::vector<double> key = keys_of(g, 4);
  EXPECT_EQ(key[3], std::numeric_limits<double>::infinity());
  EXPECT_EQ(key[5], std::numeric_limits<double>::infinity());
  EXPECT_LT(key[2], 1.0) << "an undisturbed cell keeps its key";
}

// Each direction turning counter-clockwise from the one before (by at most
// pi), but the last past pi from the straight step: the turns alone pass,
// the order by angle does not (sorted, the last comes first).
TEST(KernelChamfer, GapKeysRefuseDirectionsThatWrapPastPi) {
  Grid g = lane(6, 8, 0.25, 0.25, 0, 0, 0, 8);
  auto idx = [&](int r, int c) { return static_cast<std::size_t>(r) * g.cols + c; };
  const int r = 4, c = 3;
  const double deg[kernels::kGapDirections] = {-90, -45, -20, -10, 0, 10, 20, 45, 215};
  for (int k = 0; k < kernels::kGapDirections; ++k) {
    const std::size_t a = idx(r - kernels::kGapSources[k][0], c + kernels::kGapSources[k][1]);
    const double th = deg[k] * M_PI / 180.0;
    g.x[a] = static_cast<float>(g.x[idx(r, c)] - 0.25 * std::cos(th));
    g.y[a] = static_cast<float>(g.y[idx(r, c)] - 0.25 * std::sin(th));
  }
  EXPECT_NEAR(brute_key(g, r, c), 1.0 - std::cos(55 * M_PI / 180.0), 1e-6);
  EXPECT_EQ(keys_of(g, r)[static_cast<std::size_t>(c)], std::numeric_limits<double>::infinity());
}

TEST(KernelChamfer, AffineExcessIsTheScalarLoopsBits) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + trial % 23, c0 = trial % 3;
    std::vector<float> x(n), y(n), xs(n), ys(n);
    for (int i = 0; i < n; ++i) {
      x[i] = static_cast<float>(u(rng)), y[i] = static_cast<float>(u(rng) + 1.0);
      xs[i] = static_cast<float>(u(rng)), ys[i] = static_cast<float>(u(rng));
    }
    const double th = u(rng), nx = std::cos(th), ny = std::sin(th), a = u(rng), b = 0.1 * u(rng);
    double want = 0;
    for (int i = 0; i < n; ++i) {
      const double dx = static_cast<double>(x[i]) - xs[i], dy = static_cast<double>(y[i]) - ys[i];
      want = std::max(want, a + b * (c0 + i) - (dx * nx + dy * ny));
    }
    const double got = kernels::affine_excess(x.data(), y.data(), xs.data(), ys.data(), n, c0, nx, ny, a, b);
    EXPECT_EQ(got, want) << "trial " << trial;
    // Lowered by it, the bound lies under every projection (within rounding).
    for (int i = 0; i < n; ++i) {
      const double dx = static_cast<double>(x[i]) - xs[i], dy = static_cast<double>(y[i]) - ys[i];
      EXPECT_LE(a - got + b * (c0 + i), dx * nx + dy * ny + 1e-12);
    }
  }
}

}  // namespace
}  // namespace umbra
