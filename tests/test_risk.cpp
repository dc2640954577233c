// Risk kernels against independent references: libm, numerical integration
// of the Gaussian density, the injury formulas written out, and a plain
// scalar re-implementation of the whole pair risk (the oracle).
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "umbra/kernels/risk.hpp"

namespace umbra {
namespace {

using kernels::box_probability;
using kernels::box_probability_diag;
using kernels::normal_cdf;
using kernels::vexp;

TEST(RiskKernels, ExpMatchesLibm) {
  double worst = 0;
  for (double x = -700; x <= 700; x += 0.0137) worst = std::max(worst, std::fabs(vexp(x) / std::exp(x) - 1.0));
  EXPECT_LT(worst, 1e-14);
  EXPECT_EQ(vexp(-1e6), std::exp(-700.0));  // clamped, not garbage
}

TEST(RiskKernels, NormalCdfWithin1e7OfErfc) {
  double worst = 0;
  for (double x = -12; x <= 12; x += 0.001)
    worst = std::max(worst, std::fabs(normal_cdf(x) - 0.5 * std::erfc(-x / std::sqrt(2.0))));
  EXPECT_LT(worst, 1e-7);
}

// Gaussian mass in [-a,a]x[-b,b] by brute force: composite Simpson in u of the
// exact conditional mass in w (std::erfc), 4000 panels over mu +- 9 sigma.
double reference_box(double mu, double mw, double suu, double suw, double sww, double a, double b) {
  const double su = std::sqrt(suu), slope = suw / suu, s = std::sqrt(sww - suw * slope);
  const double lo = std::max(-a, mu - 9 * su), hi = std::min(a, mu + 9 * su);
  if (hi <= lo) return 0;
  const int n = 4000;
  const double h = (hi - lo) / n;
  auto phi = [](double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); };
  auto f = [&](double u) {
    const double z = (u - mu) / su, m = mw + slope * (u - mu);
    return std::exp(-0.5 * z * z) / (su * std::sqrt(2 * M_PI)) * (phi((b - m) / s) - phi((-b - m) / s));
  };
  double sum = f(lo) + f(hi);
  for (int i = 1; i < n; ++i) sum += (i % 2 ? 4 : 2) * f(lo + i * h);
  return sum * h / 3;
}

TEST(RiskKernels, BoxProbabilityAgainstNumericalIntegration) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pos(-5, 5), var(0.01, 4), rho(-0.99, 0.99);
  const double a = 0.5 * (4.508 + 1.0), b = 0.5 * (1.61 + 1.0);
  double worst_diag = 0, worst_general = 0;
  for (int k = 0; k < 400; ++k) {
    const double mu = pos(rng), mw = pos(rng), vu = var(rng), vw = var(rng), r = rho(rng);
    const double uw = r * std::sqrt(vu * vw);
    worst_general = std::max(
        worst_general, std::fabs(box_probability(mu, mw, vu, uw, vw, a, b) - reference_box(mu, mw, vu, uw, vw, a, b)));
    worst_diag = std::max(worst_diag, std::fabs(box_probability_diag(mu, mw, std::sqrt(vu), std::sqrt(vw), a, b) -
                                                reference_box(mu, mw, vu, 0.0, vw, a, b)));
  }
  std::printf("box probability, worst |error| over 400 random cases: diagonal %.2e, correlated %.2e\n", worst_diag,
              worst_general);
  // The bound is 1e-3; both are far inside it (docs/safety.md).
  EXPECT_LT(worst_diag, 1e-6);
  EXPECT_LT(worst_general, 1e-5);
  // A nearly singular covariance: the step of the inner CDF sits on a panel edge.
  EXPECT_NEAR(box_probability(0.3, 0.1, 1.0, 0.999 * 0.5, 0.25, a, b), reference_box(0.3, 0.1, 1.0, 0.4995, 0.25, a, b),
              1e-4);
  // Centred, tiny variance: all the mass is inside.
  EXPECT_NEAR(box_probability_diag(0, 0, 0.01, 0.01, a, b), 1.0, 1e-9);
  EXPECT_NEAR(box_probability(0, 0, 1e-4, 0, 1e-4, a, b), 1.0, 1e-6);
  // Far away: none.
  EXPECT_LT(box_probability_diag(20, 0, 0.3, 0.3, a, b), 1e-12);
}

// The injury models written out from the reference notes.
double logistic(double z) { return 1.0 / (1.0 + std::exp(z)); }

TEST(RiskKernels, HarmFollowsTheLogisticModels) {
  // harm_parties "both" (strict): the larger of the ego occupants' and the other party's.
  kernels::RiskParams p;
  p.ego_mass_kg = 1093;
  p.harm_both_parties = true;
  // Ego at 10 m/s heading +x hits a standing pedestrian (75 kg) in front.
  const double dv = 10.0, dv_ped = dv * 1093 / (1093 + 75.0), dv_ego = dv * 75 / (1093 + 75.0);
  const double ped = logistic(3.164 - 0.288 * dv_ped), ego = logistic(4.457 - 0.177 * dv_ego);
  EXPECT_NEAR(kernels::collision_harm(10, 1, 0, 0, 1, 0, 2, 0, 75, false, p), std::max(ped, ego), 1e-12);
  // Head-on car crash, 10 m/s each, equal masses: dv 20 split in half, both front.
  const double car = logistic(4.457 - 0.177 * 10.0);
  EXPECT_NEAR(kernels::collision_harm(10, 1, 0, 10, -1, 0, 3, 0, 1093, true, p), car, 1e-12);
  // Side impact on the ego (agent at +y, driving -y): side offset 0.244 for the
  // ego; for the agent the ego lies straight ahead (front).
  const double dv_side = std::sqrt(100.0 + 100.0) * 0.5;
  const double side_ego = logistic(4.457 - 0.177 * dv_side - 0.244), side_agent = logistic(4.457 - 0.177 * dv_side);
  EXPECT_NEAR(kernels::collision_harm(10, 1, 0, 10, 0, -1, 0, 2, 1093, true, p), std::max(side_ego, side_agent), 1e-12);
  // Rear: an agent behind the ego, driving into it: -0.431 for the ego.
  const double dv_rear = 5.0 * 0.5;
  EXPECT_NEAR(kernels::collision_harm(5, 1, 0, 10, 1, 0, -3, 0, 1093, true, p),
              std::max(logistic(4.457 - 0.177 * dv_rear + 0.431), logistic(4.457 - 0.177 * dv_rear)), 1e-12);
  // harm_parties "phantom" (the reference, the default): the other party's only.
  p.harm_both_parties = false;
  EXPECT_NEAR(kernels::collision_harm(10, 1, 0, 0, 1, 0, 2, 0, 75, false, p), ped, 1e-12);
  EXPECT_NEAR(kernels::collision_harm(10, 1, 0, 10, 0, -1, 0, 2, 1093, true, p), side_agent, 1e-12);
  // The reference's car phantom: 4.8 x 2.0 m scaled by (1.2, 1.3), -1333.5 + 526.9 (L W)^0.8 kg = about 3,260 kg;
  // a head-on crash at 10 m/s each splits dv 20 by the masses.
  const double m_car = -1333.5 + 526.9 * std::pow(4.8 * 1.2 * 2.0 * 1.3, 0.8);
  EXPECT_NEAR(m_car, 3259.6, 1.0);
  EXPECT_NEAR(kernels::collision_harm(10, 1, 0, 10, -1, 0, 3, 0, m_car, true, p),
              logistic(4.457 - 0.177 * 20.0 * 1093 / (1093 + m_car)), 1e-12);
}

// The scalar oracle: the whole pair risk as plain loops with libm, no SoA
// views, no prefilter, no SIMD. Same formulas (the normal CDF is the same
// Chebyshev fit, with std::exp).
double oracle_cdf(double x) {
  const double z = std::fabs(x) / std::sqrt(2.0), t = 1.0 / (1.0 + 0.5 * z);
  const double e =
      t *
      std::exp(-z * z - 1.26551223 +
               t * (1.00002368 +
                    t * (0.37409196 +
                         t * (0.09678418 +
                              t * (-0.18628806 +
                                   t * (0.27886807 +
                                        t * (-1.13520398 + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277)))))))));
  return x >= 0 ? 1 - 0.5 * e : 0.5 * e;
}

struct OracleOut {
  double max_risk = 0, max_prob = 0, harm_at = 0;
};

OracleOut oracle(const std::vector<double>& ex, const std::vector<double>& ey, const std::vector<double>& eh,
                 const std::vector<double>& ev, const std::vector<double>& ax, const std::vector<double>& ay,
                 const std::vector<double>& ah, const std::vector<double>& av, const std::vector<double>& var,
                 double mass, bool prot, const kernels::RiskParams& p) {
  OracleOut o;
  int prob_t = -1;
  std::vector<double> harms;
  for (std::size_t t = 0; t < ex.size(); ++t) {
    const double dx = ax[t] - ex[t], dy = ay[t] - ey[t];
    const double c = std::cos(eh[t]), s = std::sin(eh[t]);
    const double u = c * dx + s * dy, w = -s * dx + c * dy, sd = std::sqrt(std::max(var[t], p.min_variance_m2));
    double prob = 0;
    if (std::hypot(dx, dy) <= p.max_distance_m)
      prob = std::max(0.0, oracle_cdf((p.half_length_m - u) / sd) - oracle_cdf((-p.half_length_m - u) / sd)) *
             std::max(0.0, oracle_cdf((p.half_width_m - w) / sd) - oracle_cdf((-p.half_width_m - w) / sd));
    // Harm, written out.
    const double vrel =
        std::sqrt(std::max(0.0, ev[t] * ev[t] + av[t] * av[t] - 2 * ev[t] * av[t] * std::cos(eh[t] - ah[t])));
    const double dve = vrel * mass / (p.ego_mass_kg + mass), dva = vrel * p.ego_mass_kg / (p.ego_mass_kg + mass);
    const double dist = std::hypot(dx, dy) + 1e-12;
    auto offset = [&](double cosb) { return cosb > std::sqrt(0.5) ? 0.0 : cosb < -std::sqrt(0.5) ? -0.431 : 0.244; };
    const double he = logistic(4.457 - 0.177 * dve - offset((dx * c + dy * s) / dist));
    const double ha =
        prot ? logistic(4.457 - 0.177 * dva - offset(-(dx * std::cos(ah[t]) + dy * std::sin(ah[t])) / dist))
             : logistic(3.164 - 0.288 * dva);
    const double harm = p.harm_both_parties ? std::max(he, ha) : ha;
    harms.push_back(harm);
    o.max_risk = std::max(o.max_risk, prob * harm);
    if (prob > o.max_prob) {
      o.max_prob = prob;
      prob_t = static_cast<int>(t);
    }
  }
  if (prob_t >= 0 && o.max_prob > p.harm_probability_min) o.harm_at = harms[static_cast<std::size_t>(prob_t)];
  return o;
}

TEST(RiskKernels, PairRiskEqualsTheScalarOracle) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> pos(-8, 8), ang(-M_PI, M_PI), spd(0, 14);
  const int T = 31, N = 60, M = 12;
  std::vector<double> tx(N * T), ty(N * T), th(N * T), tc(N * T), ts(N * T), tv(N * T);
  std::vector<double> px(M * T), py(M * T), ph(M * T), pc(M * T), ps(M * T), pv(M * T), vxx(M * T), vxy(M * T, 0.0);
  std::vector<double> mass(M);
  std::vector<std::uint8_t> prot(M), iso(M, 1);
  for (int i = 0; i < N; ++i) {
    double x = pos(rng), y = pos(rng), h = ang(rng), v = spd(rng);
    for (int t = 0; t < T; ++t) {
      const int k = i * T + t;
      tx[k] = x;
      ty[k] = y;
      th[k] = h;
      tv[k] = v;
      tc[k] = std::cos(h);
      ts[k] = std::sin(h);
      x += 0.1 * v * std::cos(h);
      y += 0.1 * v * std::sin(h);
      h += 0.02;
    }
  }
  for (int j = 0; j < M; ++j) {
    double x = pos(rng), y = pos(rng), h = ang(rng), v = spd(rng);
    mass[j] = j % 3 == 0 ? 75 : 1500;
    prot[j] = j % 3 != 0;
    for (int t = 0; t < T; ++t) {
      const int k = j * T + t;
      px[k] = x;
      py[k] = y;
      ph[k] = h;
      pv[k] = v;
      pc[k] = std::cos(h);
      ps[k] = std::sin(h);
      vxx[k] = 0.1 * std::pow(1.05, t);
      x += 0.1 * v * std::cos(h);
      y += 0.1 * v * std::sin(h);
    }
  }
  kernels::TrajectoryView tr{N, T, tx.data(), ty.data(), tc.data(), ts.data(), tv.data()};
  kernels::PredictionView pr{M,          T,          px.data(),  py.data(),   pc.data(),   ps.data(), pv.data(),
                             vxx.data(), vxy.data(), vxx.data(), mass.data(), prot.data(), iso.data()};
  kernels::RiskParams p;
  p.half_length_m = 2.754;
  p.half_width_m = 1.305;
  int nonzero = 0;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < M; ++j) {
      p.harm_both_parties = (i + j) % 2 == 0;  // both harm models, the other party's (the reference) and the larger
      auto sl = [&](const std::vector<double>& v, int row) {
        return std::vector<double>(v.begin() + row * T, v.begin() + row * T + T);
      };
      const OracleOut o = oracle(sl(tx, i), sl(ty, i), sl(th, i), sl(tv, i), sl(px, j), sl(py, j), sl(ph, j), sl(pv, j),
                                 sl(vxx, j), mass[j], prot[j], p);
      const kernels::PairRisk k = kernels::pair_risk(tr, i, pr, j, p);
      EXPECT_NEAR(k.max_risk, o.max_risk, 1e-9);
      EXPECT_NEAR(k.max_probability, o.max_prob, 1e-9);
      EXPECT_NEAR(k.harm_at_max_probability, o.harm_at, 1e-9);
      nonzero += o.max_risk > 1e-3;
    }
  EXPECT_GT(nonzero, 20);  // the random case does exercise collisions
  // The general (correlated) path gives the same for an isotropic covariance.
  std::vector<std::uint8_t> general(M, 0);
  pr.isotropic = general.data();
  for (int i = 0; i < N; i += 7)
    for (int j = 0; j < M; ++j)
      EXPECT_NEAR(
          kernels::pair_risk(tr, i, pr, j, p).max_risk,
          [&] {
            pr.isotropic = iso.data();
            auto r = kernels::pair_risk(tr, i, pr, j, p).max_risk;
            pr.isotropic = general.data();
            return r;
          }(),
          1e-6);
}

}  // namespace
}  // namespace umbra
