// Risk kernels: the probability that a Gaussian position falls inside the
// (enlarged) ego box, logistic injury (harm) models, and the risk of one
// trajectory against one prediction over a horizon. Plain functions over flat
// arrays; no allocation, no I/O, no threads (the engine runs trajectories in
// parallel).
//
// Everything per time step is branch-free (selects, not jumps) so the step
// loop vectorises under `#pragma omp simd`: exp and the normal CDF are
// implemented here for that reason (libm's are scalar calls).
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

namespace umbra::kernels {

// Longest horizon pair_risk() accepts, in steps (its per-step scratch lives
// on the stack). 3 s at 0.1 s is 31 steps.
inline constexpr int kMaxRiskSteps = 256;

// e^x, relative error below 2e-15 on [-700, 700] (x is clamped to it):
// Cody-Waite reduction by ln 2 and a degree-12 Taylor polynomial on |r| <= ln2/2.
inline double vexp(double x) {
  x = std::min(700.0, std::max(-700.0, x));
  constexpr double kLog2e = 1.4426950408889634;
  constexpr double kLn2Hi = 0.693147180369123816490;  // ln 2 split so k * kLn2Hi is exact
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  constexpr double kShifter = 6755399441055744.0;  // 1.5 * 2^52: adding it rounds to an integer
  const double n = x * kLog2e + kShifter;
  const double k = n - kShifter;
  const double r = (x - k * kLn2Hi) - k * kLn2Lo;
  double p = 1.0 / 479001600.0;  // 1/12!
  p = p * r + 1.0 / 39916800.0;
  p = p * r + 1.0 / 3628800.0;
  p = p * r + 1.0 / 362880.0;
  p = p * r + 1.0 / 40320.0;
  p = p * r + 1.0 / 5040.0;
  p = p * r + 1.0 / 720.0;
  p = p * r + 1.0 / 120.0;
  p = p * r + 1.0 / 24.0;
  p = p * r + 1.0 / 6.0;
  p = p * r + 0.5;
  p = p * r + 1.0;
  p = p * r + 1.0;
  // The low bits of n hold k (two's complement); 2^k built in the exponent field.
  const std::uint64_t bits = std::bit_cast<std::uint64_t>(n) - std::bit_cast<std::uint64_t>(kShifter);
  const std::uint64_t scale = (bits + 1023u) << 52;
  return p * std::bit_cast<double>(scale);
}

// Standard normal CDF, absolute error below 1e-7 everywhere: the Chebyshev
// fit of erfc (Numerical Recipes' erfcc, fractional error < 1.2e-7).
inline double normal_cdf(double x) {
  const double z = std::fabs(x) * 0.70710678118654752440;  // |x| / sqrt(2)
  const double t = 1.0 / (1.0 + 0.5 * z);
  const double poly =
      -z * z - 1.26551223 +
      t * (1.00002368 +
           t * (0.37409196 +
                t * (0.09678418 +
                     t * (-0.18628806 +
                          t * (0.27886807 +
                               t * (-1.13520398 + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277))))))));
  const double erfc_z = t * vexp(poly);
  // Phi(x) = erfc(-x/sqrt 2) / 2.
  return x >= 0 ? 1.0 - 0.5 * erfc_z : 0.5 * erfc_z;
}

// P(|U| <= a, |W| <= b) for independent U ~ N(mu, su^2), W ~ N(mw, sw^2);
// su, sw > 0. Exact up to normal_cdf's error (4 evaluations).
inline double box_probability_diag(double mu, double mw, double su, double sw, double a, double b) {
  const double pu = normal_cdf((a - mu) / su) - normal_cdf((-a - mu) / su);
  const double pw = normal_cdf((b - mw) / sw) - normal_cdf((-b - mw) / sw);
  return std::max(0.0, pu) * std::max(0.0, pw);
}

// The same for a correlated Gaussian with covariance [suu suw; suw sww]
// (positive definite): integrates the conditional normal of W given U over
// |U| <= a (cut at mu +- 8 sigma) with 8-node Gauss-Legendre on sub-panels
// at most 2 sigma wide, within three panels split where the conditional mean
// of W crosses +-b (so the near-step of a nearly singular covariance falls on
// a panel edge). Error against numerical integration: see tests/test_risk.cpp
// and docs/safety.md. At most 3 * 8 * 8 nodes (3 exp each).
double box_probability(double mu, double mw, double suu, double suw, double sww, double a, double b);

// Logistic injury probability (harm in [0, 1]) for a collision with change
// of speed dv (m/s). Unprotected: pedestrians and cyclists; protected: the
// occupants of a car or truck, with a crash-angle offset c (front 0, side,
// rear).
struct HarmCoefficients {
  double unprotected_const = 3.164, unprotected_per_mps = 0.288;
  double protected_const = 4.457, protected_per_mps = 0.177;
  double side_offset = 0.244, rear_offset = -0.431;  // added to the linear term
  double front_cos = 0.70710678118654752440;         // |bearing| < 45 deg: front
};

// Everything pair_risk() needs besides the two paths.
struct RiskParams {
  double half_length_m = 0;  // ego box (footprint enlarged by the margins), along its heading
  double half_width_m = 0;
  double ego_mass_kg = 1093;
  double max_distance_m = 10;          // centres farther apart: probability 0
  double min_variance_m2 = 1e-6;       // floor on variances (a point mass is not integrable)
  double harm_probability_min = 0.01;  // harm counts for the rejection at probabilities above this
  bool harm_both_parties = false;      // harm = max(ego occupants', other party's); false: the other party's only
  HarmCoefficients harm;
};

// Ego trajectories: `count` x `steps`, row-major (trajectory i, step t at
// i * steps + t). Headings as cosine and sine.
struct TrajectoryView {
  int count = 0, steps = 0;
  const double *x = nullptr, *y = nullptr, *cos_h = nullptr, *sin_h = nullptr, *v = nullptr;
};

// Agent predictions: `count` x `steps`, row-major, with the position
// covariance per step and the agent's mass and protection per prediction.
// isotropic[j] != 0 promises var_xy == 0 and var_xx == var_yy at every step
// (then the fast product form is exact).
struct PredictionView {
  int count = 0, steps = 0;
  const double *x = nullptr, *y = nullptr, *cos_h = nullptr, *sin_h = nullptr, *v = nullptr;
  const double *var_xx = nullptr, *var_xy = nullptr, *var_yy = nullptr;
  const double* mass_kg = nullptr;             // per prediction
  const std::uint8_t* is_protected = nullptr;  // per prediction: car/truck occupants
  const std::uint8_t* isotropic = nullptr;     // per prediction
};

struct PairRisk {
  double max_risk = 0;         // max over steps of probability * harm
  int risk_step = -1;          // first step of that maximum (-1: no risk)
  double max_probability = 0;  // max over steps of the collision probability
  int probability_step = -1;
  double harm_at_max_probability = 0;  // 0 unless max_probability > harm_probability_min
};

// Risk of trajectory i against prediction j over the first
// min(tr.steps, pr.steps) steps (at most kMaxRiskSteps). Per step:
// probability = mass of the prediction's Gaussian inside the ego box (in the
// ego frame), harm = harm to the agent (the reference), or with
// harm_both_parties max(harm to the ego's occupants, harm to the agent),
// with the change of speed split by the mass ratio and the crash angle from
// the bearing of each party seen from the other. O(steps).
PairRisk pair_risk(const TrajectoryView& tr, int i, const PredictionView& pr, int j, const RiskParams& p);

// Harm of one collision (the per-step formula of pair_risk, exposed for
// tests and the scalar oracle). (dx, dy): agent minus ego position.
double collision_harm(double ego_v, double ego_cos, double ego_sin, double agent_v, double agent_cos, double agent_sin,
                      double dx, double dy, double agent_mass_kg, bool agent_protected, const RiskParams& p);

}  // namespace umbra::kernels
