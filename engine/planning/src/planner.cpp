#include "umbra/planner.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "umbra/geometry.hpp"

namespace umbra {
namespace {

// Below this speed along the path the heading follows the path, not the
// (ill-defined) direction of motion.
constexpr double kSlowMps = 0.1;
// Curvature is measured between samples at least this far apart.
constexpr double kMinCurvatureStepM = 0.05;

struct Quartic {  // s(t) = s0 + v0 t + a0/2 t^2 + c3 t^3 + c4 t^4 up to T, then constant speed
  double s0, v0, a0, c3, c4, T;
  Quartic(double s0_, double v0_, double a0_, double v1, double T_) : s0(s0_), v0(v0_), a0(a0_), T(T_) {
    const double dv = v1 - v0 - a0 * T;
    c3 = (dv * 12 * T * T + 4 * a0 * T * T * T) / (12 * std::pow(T, 4));
    c4 = (-3 * a0 * T * T - 6 * T * dv) / (12 * std::pow(T, 4));
  }
  void at(double t, double& s, double& v, double& a, double& j) const {
    const double u = std::min(t, T);
    s = s0 + v0 * u + 0.5 * a0 * u * u + c3 * u * u * u + c4 * u * u * u * u;
    v = v0 + a0 * u + 3 * c3 * u * u + 4 * c4 * u * u * u;
    a = a0 + 6 * c3 * u + 12 * c4 * u * u;
    j = 6 * c3 + 24 * c4 * u;
    if (t > T) {
      s += v * (t - T);
      a = j = 0;
    }
  }
};

struct Quintic {  // d(t) from (d0, d0', d0'') to (d1, 0, 0) at T, then constant
  double c0, c1, c2, c3, c4, c5, T;
  Quintic(double d0, double v0, double a0, double d1, double T_) : c0(d0), c1(v0), c2(0.5 * a0), T(T_) {
    const double h = d1 - d0 - v0 * T - 0.5 * a0 * T * T, g = -v0 - a0 * T, k = -a0;
    c3 = (10 * h - 4 * g * T + 0.5 * k * T * T) / std::pow(T, 3);
    c4 = (-15 * h + 7 * g * T - k * T * T) / std::pow(T, 4);
    c5 = (6 * h - 3 * g * T + 0.5 * k * T * T) / std::pow(T, 5);
  }
  void at(double t, double& d, double& v, double& a, double& j) const {
    const double u = std::min(t, T);
    d = c0 + c1 * u + c2 * u * u + c3 * u * u * u + c4 * std::pow(u, 4) + c5 * std::pow(u, 5);
    v = c1 + 2 * c2 * u + 3 * c3 * u * u + 4 * c4 * u * u * u + 5 * c5 * std::pow(u, 4);
    a = 2 * c2 + 6 * c3 * u + 12 * c4 * u * u + 20 * c5 * u * u * u;
    j = 6 * c3 + 24 * c4 * u + 60 * c5 * u * u;
    if (t > T) v = a = j = 0;
  }
};

}  // namespace

FrenetPlanner::FrenetPlanner(const RoadNetwork& net, const CurvilinearFrame& gamma, std::vector<int> route_lanes,
                             const PlannerConfig& cfg, double dt_s)
    : net_(net), gamma_(gamma), route_lanes_(std::move(route_lanes)), cfg_(cfg), dt_s_(dt_s) {
  if (!(dt_s > 0)) throw std::invalid_argument("planner: dt must be positive");
  if (cfg.end_times_s.empty() || cfg.lateral_offsets_m.empty() || !(cfg.speed_step_mps > 0) ||
      !(cfg.desired_speed_mps >= 0) || !(cfg.horizon_s > 0))
    throw std::invalid_argument("planner: empty sampling set (end times, offsets, speed step, horizon)");
  for (double t : cfg.end_times_s)
    if (!(t > 0)) throw std::invalid_argument("planner: end times must be positive");
  steps_ = static_cast<int>(std::lround(cfg.horizon_s / dt_s)) + 1;
}

const FrenetState& FrenetPlanner::frenet(int i, int t) const {
  return frenet_[static_cast<std::size_t>(i) * static_cast<std::size_t>(steps_) + static_cast<std::size_t>(t)];
}

// One candidate: its Frenet states and world trajectory per step, whether it
// is drivable (kinematics and road), ok (drivable and collision-free), its
// cost and its targets.
struct FrenetPlanner::Sample {
  double cost;
  bool ok;
  bool drivable;  // kinematics and road (collisions aside)
  double v_end, t_end;
  std::vector<FrenetState> f;
  std::vector<double> x, y, h, v;
};

// Steps: (1) the target speeds; (2) one candidate per end time x end offset x
// target speed, in that (sampling) order: trajectory, kinematic and road
// checks, cost, collision check; (3) sorted by cost into feasible() and
// rejected(), with the fallback.
void FrenetPlanner::plan(const FrenetState& st, std::span<const ObstacleForecast> obstacles) {
  const std::vector<double> speeds = target_speeds();
  std::vector<Sample> all;
  for (double t_end : cfg_.end_times_s)
    for (double d_end : cfg_.lateral_offsets_m)
      for (double v_end : speeds) {
        Sample c = sample(st, t_end, d_end, v_end);
        const bool free = collision_free(c, obstacles);
        c.ok = c.drivable && free;
        all.push_back(std::move(c));
      }
  store_sorted(all);
}

// Step 1: 0, step, 2 step, ... up to the desired speed, which is always the
// last.
std::vector<double> FrenetPlanner::target_speeds() const {
  std::vector<double> speeds;
  for (double v = 0; v <= cfg_.desired_speed_mps + 1e-9; v += cfg_.speed_step_mps) speeds.push_back(v);
  if (speeds.back() < cfg_.desired_speed_mps - 1e-9) speeds.push_back(cfg_.desired_speed_mps);
  return speeds;
}

// Step 2: the candidate reaching speed v_end and offset d_end at t_end:
// quartic s(t), quintic d(t), sampled every dt; kinematic limits (accel,
// decel, no reversing, curvature) and the road (some non-walkable lanelet
// holds every point) checked on the way; cost from jerk, speed and offset.
FrenetPlanner::Sample FrenetPlanner::sample(const FrenetState& st, double t_end, double d_end, double v_end) const {
  const int T = steps_;
  Sample c;
  c.v_end = v_end;
  c.t_end = t_end;
  c.f.resize(static_cast<std::size_t>(T));
  c.x.resize(static_cast<std::size_t>(T));
  c.y.resize(static_cast<std::size_t>(T));
  c.h.resize(static_cast<std::size_t>(T));
  c.v.resize(static_cast<std::size_t>(T));
  const Quartic lon(st.s, st.s_d, st.s_dd, v_end, t_end);
  const Quintic lat(st.d, st.d_d, st.d_dd, d_end, t_end);
  bool kin = true, road = true;
  double jerk = 0, offset = 0;
  for (int k = 0; k < T; ++k) {
    const double t = k * dt_s_;
    FrenetState& f = c.f[static_cast<std::size_t>(k)];
    double jl, jd;
    lon.at(t, f.s, f.s_d, f.s_dd, jl);
    lat.at(t, f.d, f.d_d, f.d_dd, jd);
    jerk += (jl * jl + jd * jd) * dt_s_;
    offset += f.d * f.d / T;
    if (f.s_dd > cfg_.max_accel_mps2 + 1e-9 || f.s_dd < -cfg_.max_decel_mps2 - 1e-9 || f.s_d < -kSlowMps) kin = false;
    const Vec2 p = gamma_.point(f.s, f.d);
    const double hp = gamma_.heading(f.s);
    const std::size_t kk = static_cast<std::size_t>(k);
    c.x[kk] = p.x();
    c.y[kk] = p.y();
    c.h[kk] = f.s_d > kSlowMps ? hp + std::atan2(f.d_d, f.s_d) : (k > 0 ? c.h[kk - 1] : hp);
    c.v[kk] = std::max(0.0, std::hypot(f.s_d, f.d_d));
    if (k > 0) {
      const double step = std::hypot(c.x[kk] - c.x[kk - 1], c.y[kk] - c.y[kk - 1]);
      if (step > kMinCurvatureStepM && std::fabs(wrap_angle(c.h[kk] - c.h[kk - 1])) / step > cfg_.max_curvature_1pm)
        kin = false;
    }
    bool on_road = false;
    for (int l : net_.lanes_at(p)) on_road = on_road || !net_.lane(l).walkable;
    road = road && on_road;
  }
  c.drivable = kin && road;
  const double short_of = std::max(0.0, cfg_.desired_speed_mps - v_end);
  c.cost = cfg_.w_jerk * jerk + cfg_.w_speed * short_of * short_of + cfg_.w_offset * offset;
  return c;
}

// Step 2, collisions: the ego box, grown by obstacle_margin_m, against each
// obstacle's predicted box at the same step (as far as its forecast goes).
bool FrenetPlanner::collision_free(const Sample& c, std::span<const ObstacleForecast> obstacles) const {
  const int T = steps_;
  bool free = true;
  for (const ObstacleForecast& o : obstacles)
    for (int k = 0; k < T && free && k < static_cast<int>(o.centre.size()); ++k) {
      const std::size_t kk = static_cast<std::size_t>(k);
      if (boxes_overlap(Vec2(c.x[kk], c.y[kk]), c.h[kk], cfg_.ego_length_m + 2 * cfg_.obstacle_margin_m,
                        cfg_.ego_width_m + 2 * cfg_.obstacle_margin_m, o.centre[kk], o.heading_rad[kk], o.length_m,
                        o.width_m))
        free = false;
    }
  return free;
}

// Step 3: candidates in cost order (stable: ties keep the sampling order),
// split into feasible (with their Frenet states and costs) and rejected; the
// fallback is the drivable one of lowest end speed, then earliest end time.
void FrenetPlanner::store_sorted(const std::vector<Sample>& all) {
  const int T = steps_;
  std::vector<std::size_t> order(all.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return all[a].cost < all[b].cost; });
  int nf = 0, nr = 0;
  for (const Sample& c : all) (c.ok ? nf : nr)++;
  feasible_.resize(nf, T);
  rejected_.resize(nr, T);
  cost_.assign(static_cast<std::size_t>(nf), 0);
  frenet_.assign(static_cast<std::size_t>(nf) * T, {});
  int fi = 0, ri = 0;
  const Sample* brake = nullptr;
  for (std::size_t o : order) {
    const Sample& c = all[o];
    TrajectoryBatch& b = c.ok ? feasible_ : rejected_;
    const int i = c.ok ? fi++ : ri++;
    for (int k = 0; k < T; ++k) {
      const std::size_t dst = static_cast<std::size_t>(i) * T + k, src = static_cast<std::size_t>(k);
      b.x[dst] = c.x[src];
      b.y[dst] = c.y[src];
      b.orientation_rad[dst] = c.h[src];
      b.velocity_mps[dst] = c.v[src];
      if (c.ok) frenet_[dst] = c.f[src];
    }
    if (c.ok) cost_[static_cast<std::size_t>(i)] = c.cost;
    if (c.drivable && (!brake || c.v_end < brake->v_end || (c.v_end == brake->v_end && c.t_end < brake->t_end)))
      brake = &c;
  }
  store_fallback(brake);
}

// Step 3, fallback: a batch of one (none when nothing is drivable).
void FrenetPlanner::store_fallback(const Sample* brake) {
  const int T = steps_;
  fallback_.resize(brake ? 1 : 0, T);
  fallback_frenet_.clear();
  if (brake) {
    for (int k = 0; k < T; ++k) {
      const std::size_t kk = static_cast<std::size_t>(k);
      fallback_.x[kk] = brake->x[kk];
      fallback_.y[kk] = brake->y[kk];
      fallback_.orientation_rad[kk] = brake->h[kk];
      fallback_.velocity_mps[kk] = brake->v[kk];
    }
    fallback_frenet_ = brake->f;
  }
}

}  // namespace umbra
