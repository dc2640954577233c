#include "umbra/kernels/risk.hpp"

#include <array>

namespace umbra::kernels {
namespace {

constexpr int kNodes = 8;  // Gauss-Legendre nodes per sub-panel
// Sub-panels at most this many standard deviations of U wide: one Gauss-Legendre
// rule over the whole +-8 sigma misses ~1e-3 of the Gaussian's mass.
constexpr double kSubPanelSigmas = 2.0;
constexpr int kMaxSubPanels = 8;
constexpr double kSigmaSpan = 8.0;  // the U integral is cut at mu +- 8 sigma (mass outside < 1e-15)

struct Legendre {
  std::array<double, kNodes> x{}, w{};  // on [-1, 1]
  Legendre() {
    // Newton on P_n from the Chebyshev guesses; converges to full precision.
    for (int i = 0; i < kNodes; ++i) {
      double z = std::cos(M_PI * (i + 0.75) / (kNodes + 0.5)), dp = 0;
      for (int it = 0; it < 100; ++it) {
        double p0 = 1, p1 = 0;
        for (int k = 1; k <= kNodes; ++k) {
          const double p2 = p1;
          p1 = p0;
          p0 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p2) / k;
        }
        dp = kNodes * (z * p0 - p1) / (z * z - 1.0);
        const double dz = p0 / dp;
        z -= dz;
        if (std::fabs(dz) < 1e-16) break;
      }
      x[static_cast<std::size_t>(i)] = z;
      w[static_cast<std::size_t>(i)] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
  }
};

const Legendre& legendre() {
  static const Legendre l;
  return l;
}

}  // namespace

double box_probability(double mu, double mw, double suu, double suw, double sww, double a, double b) {
  const double su = std::sqrt(suu);
  const double lo = std::max(-a, mu - kSigmaSpan * su), hi = std::min(a, mu + kSigmaSpan * su);
  if (!(hi > lo)) return 0.0;
  const double slope = suw / suu;  // conditional mean of W: mw + slope * (u - mu)
  const double s = std::sqrt(std::max(sww - suw * slope, 1e-300));
  // Where the conditional mean crosses -b and +b: panel edges.
  double x1 = lo, x2 = lo;
  if (std::fabs(slope) > 1e-300) {
    x1 = std::clamp(mu + (-b - mw) / slope, lo, hi);
    x2 = std::clamp(mu + (b - mw) / slope, lo, hi);
    if (x1 > x2) std::swap(x1, x2);
  }
  const Legendre& g = legendre();
  const double edges[4] = {lo, x1, x2, hi};
  const double inv_su = 1.0 / su, norm = inv_su * 0.39894228040143267794;  // 1/(su sqrt(2 pi))
  double total = 0;
  for (int p = 0; p < 3; ++p) {
    const double width = edges[p + 1] - edges[p];
    if (!(width > 0)) continue;
    const int subs = std::clamp(static_cast<int>(std::ceil(width / (kSubPanelSigmas * su))), 1, kMaxSubPanels);
    const double h = width / subs;
    for (int q = 0; q < subs; ++q) {
      const double half = 0.5 * h, mid = edges[p] + (q + 0.5) * h;
      double sum = 0;
      for (int k = 0; k < kNodes; ++k) {
        const double u = mid + half * g.x[static_cast<std::size_t>(k)];
        const double zu = (u - mu) * inv_su;
        const double m = mw + slope * (u - mu);
        const double inner = normal_cdf((b - m) / s) - normal_cdf((-b - m) / s);
        sum += g.w[static_cast<std::size_t>(k)] * vexp(-0.5 * zu * zu) * inner;
      }
      total += half * norm * sum;
    }
  }
  return std::clamp(total, 0.0, 1.0);
}

// Inlined into the step loop so that it vectorises.
[[gnu::always_inline]] inline double harm_of(double ego_v, double ego_cos, double ego_sin, double agent_v,
                                             double agent_cos, double agent_sin, double dx, double dy,
                                             double agent_mass_kg, bool agent_protected, const RiskParams& p) {
  const HarmCoefficients& h = p.harm;
  // Closing speed: |v_ego - v_agent| as vectors.
  const double cos_rel = ego_cos * agent_cos + ego_sin * agent_sin;
  const double dv = std::sqrt(std::max(0.0, ego_v * ego_v + agent_v * agent_v - 2.0 * ego_v * agent_v * cos_rel));
  // Momentum conservation in a plastic impact splits it by the mass ratio.
  const double m_sum = p.ego_mass_kg + agent_mass_kg;
  const double dv_ego = dv * agent_mass_kg / m_sum, dv_agent = dv * p.ego_mass_kg / m_sum;
  const double dist = std::sqrt(dx * dx + dy * dy) + 1e-12;
  // Bearing of the agent seen from the ego (cosine against the ego heading), and of the ego from the agent.
  const double cos_ego = (dx * ego_cos + dy * ego_sin) / dist;
  const double cos_agent = -(dx * agent_cos + dy * agent_sin) / dist;
  // Values, not references into the struct: a select between two loads would
  // become a masked load, which stops the step loop from vectorising.
  const double front_cos = h.front_cos, rear = h.rear_offset, side = h.side_offset;
  auto angle_offset = [=](double c) { return c > front_cos ? 0.0 : (c < -front_cos ? rear : side); };
  const double harm_ego = 1.0 / (1.0 + vexp(h.protected_const - h.protected_per_mps * dv_ego - angle_offset(cos_ego)));
  const double harm_prot =
      1.0 / (1.0 + vexp(h.protected_const - h.protected_per_mps * dv_agent - angle_offset(cos_agent)));
  const double harm_unprot = 1.0 / (1.0 + vexp(h.unprotected_const - h.unprotected_per_mps * dv_agent));
  const double other = agent_protected ? harm_prot : harm_unprot;
  const bool both = p.harm_both_parties;
  return both ? std::max(harm_ego, other) : other;
}

double collision_harm(double ego_v, double ego_cos, double ego_sin, double agent_v, double agent_cos, double agent_sin,
                      double dx, double dy, double agent_mass_kg, bool agent_protected, const RiskParams& p) {
  return harm_of(ego_v, ego_cos, ego_sin, agent_v, agent_cos, agent_sin, dx, dy, agent_mass_kg, agent_protected, p);
}

PairRisk pair_risk(const TrajectoryView& tr, int i, const PredictionView& pr, int j, const RiskParams& p) {
  const int steps = std::min({tr.steps, pr.steps, kMaxRiskSteps});
  const std::size_t ti = static_cast<std::size_t>(i) * static_cast<std::size_t>(tr.steps);
  const std::size_t pj = static_cast<std::size_t>(j) * static_cast<std::size_t>(pr.steps);
  const double *ex = tr.x + ti, *ey = tr.y + ti, *ec = tr.cos_h + ti, *es = tr.sin_h + ti, *ev = tr.v + ti;
  const double *ax = pr.x + pj, *ay = pr.y + pj, *ac = pr.cos_h + pj, *as = pr.sin_h + pj, *av = pr.v + pj;
  const double *vxx = pr.var_xx + pj, *vxy = pr.var_xy + pj, *vyy = pr.var_yy + pj;
  const double mass = pr.mass_kg[j];
  const bool prot = pr.is_protected[j] != 0;
  const double a = p.half_length_m, b = p.half_width_m, r2 = p.max_distance_m * p.max_distance_m;
  // Most pairs never come within reach: one cheap pass decides.
  int near = 0;
#pragma omp simd reduction(| : near)
  for (int t = 0; t < steps; ++t) {
    const double dx = ax[t] - ex[t], dy = ay[t] - ey[t];
    near |= dx * dx + dy * dy <= r2;
  }
  if (!near) return PairRisk{};
  double prob[kMaxRiskSteps], harm[kMaxRiskSteps];
  if (pr.isotropic[j]) {
#pragma omp simd
    for (int t = 0; t < steps; ++t) {
      const double dx = ax[t] - ex[t], dy = ay[t] - ey[t];
      const double u = ec[t] * dx + es[t] * dy, w = -es[t] * dx + ec[t] * dy;
      const double sd = std::sqrt(std::max(vxx[t], p.min_variance_m2));
      const double pb = box_probability_diag(u, w, sd, sd, a, b);
      prob[t] = dx * dx + dy * dy > r2 ? 0.0 : pb;
      harm[t] = harm_of(ev[t], ec[t], es[t], av[t], ac[t], as[t], dx, dy, mass, prot, p);
    }
  } else {
    for (int t = 0; t < steps; ++t) {
      const double dx = ax[t] - ex[t], dy = ay[t] - ey[t];
      harm[t] = harm_of(ev[t], ec[t], es[t], av[t], ac[t], as[t], dx, dy, mass, prot, p);
      if (dx * dx + dy * dy > r2) {
        prob[t] = 0.0;
        continue;
      }
      const double c = ec[t], s = es[t];
      const double u = c * dx + s * dy, w = -s * dx + c * dy;
      // The covariance in the ego frame: R^T Sigma R.
      const double xx = vxx[t], xy = vxy[t], yy = vyy[t];
      const double uu = std::max(c * c * xx + 2 * c * s * xy + s * s * yy, p.min_variance_m2);
      const double ww = std::max(s * s * xx - 2 * c * s * xy + c * c * yy, p.min_variance_m2);
      const double uw = -c * s * xx + (c * c - s * s) * xy + c * s * yy;
      prob[t] = box_probability(u, w, uu, uw, ww, a, b);
    }
  }
  PairRisk out;
  for (int t = 0; t < steps; ++t) {
    const double r = prob[t] * harm[t];
    if (r > out.max_risk) {
      out.max_risk = r;
      out.risk_step = t;
    }
    if (prob[t] > out.max_probability) {
      out.max_probability = prob[t];
      out.probability_step = t;
    }
  }
  if (out.probability_step >= 0 && out.max_probability > p.harm_probability_min)
    out.harm_at_max_probability = harm[out.probability_step];
  return out;
}

}  // namespace umbra::kernels
