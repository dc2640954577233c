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
// The yaw rate (and so the lateral acceleration, speed x yaw rate) is
// measured over this many steps (0.3 s at dt 0.1 s): the reference path's
// heading is piecewise constant per 0.5 m segment, so the heading change of a
// single step measures the vertices' noise as much as the turn.
constexpr int kYawWindowSteps = 3;
// From a gap of this many standard deviations on, the Gaussian collision
// probability exp(-gap^2 / 2) <= exp(-50) < 2e-22 per step counts as 0: with
// w_collision_probability 0.05, a thousand forecasts over a horizon change a
// cost by less than 1e-17, below the rounding of any cost over 0.1, and the
// shared set's drives are the same with it as with the exact zero (40 sigma,
// exp(-800)), while the crowd scenarios' cycles take half the time
// (docs/benchmarks.md, "The planning cycle").
constexpr double kZeroProbabilityGapSigmas = 10.0;
// An obstacle whose whole forecast stays this much beyond both that gap and
// the overlap test's reach from a candidate's whole trajectory adds nothing
// to its cost; the margin covers the rounding of the per-step projection
// (below a nanometre at a scenario's coordinates) many times.
constexpr double kFarSkipMarginM = 1.0;
// The hard check skips a step where the centres are farther apart than the
// two boxes' half diagonals together (their circumscribed circles apart,
// so no overlap) plus this: it covers the rounding of the separating-axis
// test's projections (below a nanometre) many times.
constexpr double kTouchSlackM = 1e-6;
// The road check's corridor: the route's lanes' boxes grown by this (m).
// Any size is exact (outside it the network's index answers); this one
// holds the offsets of 3 m and the path's overshoot in turns.
constexpr double kCorridorM = 6.0;
// The goal term's delay is counted up to this (s): beyond, every candidate
// is equally too late and the other terms decide.
constexpr double kGoalDelayCapS = 10.0;
// The goal test runs only this close (m, along the path) to the region's
// stretch of the path: a region off the path's centre line may be met a
// little before or after it (offsets up to 3 m, curved paths).
constexpr double kGoalTestReachM = 3.0;

struct Quartic {  // s(t) = s0 + v0 t + a0/2 t^2 + c3 t^3 + c4 t^4 up to T, then constant speed
  double s0, v0, a0, c3, c4, T;
  Quartic(double s0_, double v0_, double a0_, double v1, const EndTimePowers& P) : s0(s0_), v0(v0_), a0(a0_), T(P.t) {
    const double dv = v1 - v0 - a0 * T;
    c3 = (dv * 12 * T * T + 4 * a0 * T * T * T) / (12 * P.t4);
    c4 = (-3 * a0 * T * T - 6 * T * dv) / (12 * P.t4);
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
  Quintic(double d0, double v0, double a0, double d1, const EndTimePowers& P) : c0(d0), c1(v0), c2(0.5 * a0), T(P.t) {
    const double h = d1 - d0 - v0 * T - 0.5 * a0 * T * T, g = -v0 - a0 * T, k = -a0;
    c3 = (10 * h - 4 * g * T + 0.5 * k * T * T) / P.t3;
    c4 = (-15 * h + 7 * g * T - k * T * T) / P.t4;
    c5 = (6 * h - 3 * g * T + 0.5 * k * T * T) / P.t5;
  }
  // u4, u5: std::pow(min(t, T), 4 and 5), from the caller's tables (the
  // same values, without two pow calls per step and candidate).
  void at(double t, double u4, double u5, double& d, double& v, double& a, double& j) const {
    const double u = std::min(t, T);
    d = c0 + c1 * u + c2 * u * u + c3 * u * u * u + c4 * u4 + c5 * u5;
    v = c1 + 2 * c2 * u + 3 * c3 * u * u + 4 * c4 * u * u * u + 5 * c5 * u4;
    a = 2 * c2 + 6 * c3 * u + 12 * c4 * u * u + 20 * c5 * u * u * u;
    j = 6 * c3 + 24 * c4 * u + 60 * c5 * u * u;
    if (t > T) v = a = j = 0;
  }
};

}  // namespace

double PlannerConfig::max_curvature_1pm() const { return std::tan(max_steering_angle_rad) / wheelbase_m; }

namespace {

// The drivable lanes of the route and up to two lanes beside it on either
// side (offsets reach 3 m): where the road check looks first.
std::vector<int> lanes_near_route(const RoadNetwork& net, const std::vector<int>& route) {
  std::vector<int> out;
  for (int l : route) {
    out.push_back(l);
    for (int side = 0; side < 2; ++side) {
      int cur = l;
      for (int k = 0; k < 2; ++k) {
        cur = side == 0 ? net.lane(cur).left : net.lane(cur).right;
        if (cur < 0) break;
        out.push_back(cur);
      }
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  std::erase_if(out, [&](int l) { return net.lane(l).walkable; });
  return out;
}

// The route's lanes' boxes grown by kCorridorM: where the candidates run.
std::vector<Box2> route_corridor(const RoadNetwork& net, const std::vector<int>& route) {
  std::vector<Box2> out;
  const Vec2 grow(kCorridorM, kCorridorM);
  for (int l : route) out.push_back({net.lane(l).box.lo - grow, net.lane(l).box.hi + grow});
  return out;
}

bool boxes_meet(const Box2& a, const Box2& b) {
  return a.lo.x() <= b.hi.x() && b.lo.x() <= a.hi.x() && a.lo.y() <= b.hi.y() && b.lo.y() <= a.hi.y();
}

// `near` (lanes_near_route) followed by every other drivable lane whose box
// meets the corridor: together, every drivable lane that can hold a point
// of the corridor, so that the road check needs no other lane there.
std::vector<int> corridor_lanes(const RoadNetwork& net, std::vector<int> near, const std::vector<Box2>& corridor) {
  std::vector<unsigned char> listed(net.size(), 0);
  for (int l : near) listed[static_cast<std::size_t>(l)] = 1;
  for (const Lane& ln : net.lanes()) {
    if (ln.walkable || listed[static_cast<std::size_t>(ln.index)]) continue;
    if (std::any_of(corridor.begin(), corridor.end(), [&](const Box2& b) { return boxes_meet(b, ln.box); }))
      near.push_back(ln.index);
  }
  return near;
}

// Whether forecast o's first n centres and headings and its size are all
// finite.
bool finite_forecast(const ObstacleForecast& o, std::size_t n) {
  if (!std::isfinite(o.length_m) || !std::isfinite(o.width_m)) return false;
  for (std::size_t k = 0; k < n; ++k)
    if (!o.centre[k].allFinite() || !std::isfinite(o.heading_rad[k])) return false;
  return true;
}

}  // namespace

FrenetPlanner::FrenetPlanner(const RoadNetwork& net, const CurvilinearFrame& gamma, std::vector<int> route_lanes,
                             const PlannerConfig& cfg, double dt_s)
    : net_(net), gamma_(gamma), route_lanes_(std::move(route_lanes)), cfg_(cfg), dt_s_(dt_s) {
  if (!(dt_s > 0)) throw std::invalid_argument("planner: dt must be positive");
  if (cfg.end_times_s.empty() || cfg.lateral_offsets_m.empty() || cfg.speed_count < 1 || !(cfg.horizon_s > 0))
    throw std::invalid_argument("planner: empty sampling set (end times, offsets, speed count, horizon)");
  for (double t : cfg.end_times_s)
    if (!(t > 0)) throw std::invalid_argument("planner: end times must be positive");
  if (!(cfg.max_accel_mps2 > 0) || !(cfg.wheelbase_m > 0) || !(cfg.max_steering_angle_rad > 0))
    throw std::invalid_argument("planner: acceleration, wheelbase and steering limits must be positive");
  if (cfg_.desired_speed_mps <= 0) cfg_.desired_speed_mps = cfg_.urban_speed_mps;
  steps_ = static_cast<int>(std::lround(cfg.horizon_s / dt_s)) + 1;
  candidates_ = static_cast<int>(cfg.end_times_s.size() * cfg.lateral_offsets_m.size()) * cfg.speed_count;
  box_length_m_ = cfg_.ego_length_m + 2 * cfg_.obstacle_margin_m;
  box_width_m_ = cfg_.ego_width_m + 2 * cfg_.obstacle_margin_m;
  overlap_gap_m_ = 0.5 * std::hypot(box_length_m_, box_width_m_);
  corridor_ = route_corridor(net_, route_lanes_);
  road_lanes_ = corridor_lanes(net_, lanes_near_route(net_, route_lanes_), corridor_);
  road_query_ = net_.make_lane_query();
  fill_tables();
  const std::size_t n = static_cast<std::size_t>(candidates_), nt = n * static_cast<std::size_t>(steps_);
  cf_.resize(nt);
  for (auto* v : {&cx_, &cy_, &ch_, &cv_}) v->resize(nt);
  for (auto* v : {&ccost_, &cv_end_, &ct_end_, &cjerk_}) v->resize(n);
  cdrivable_.resize(n);
  cok_.resize(n);
  speeds_.resize(static_cast<std::size_t>(cfg.speed_count));
  order_.resize(n);
  feasible_.resize(candidates_, steps_);
  rejected_.resize(candidates_, steps_);
  cost_.reserve(n);
  frenet_.reserve(nt);
  fallback_frenet_.reserve(static_cast<std::size_t>(steps_));
}

const FrenetState& FrenetPlanner::frenet(int i, int t) const { return frenet_[at(i, t)]; }

// What every cycle would otherwise recompute per candidate: the powers of
// the end times and of the step times (the polynomials' std::pow), and the
// heading of each segment of the reference path (CurvilinearFrame::heading's
// atan2), each computed as before so that the values are the same.
void FrenetPlanner::fill_tables() {
  end_powers_.clear();
  for (double T : cfg_.end_times_s) end_powers_.push_back({T, std::pow(T, 3), std::pow(T, 4), std::pow(T, 5)});
  step_pow4_.resize(static_cast<std::size_t>(steps_));
  step_pow5_.resize(static_cast<std::size_t>(steps_));
  for (int k = 0; k < steps_; ++k) {
    const double t = k * dt_s_;
    step_pow4_[static_cast<std::size_t>(k)] = std::pow(t, 4);
    step_pow5_[static_cast<std::size_t>(k)] = std::pow(t, 5);
  }
  const std::vector<double>& arc = gamma_.arc_lengths();
  segment_heading_.clear();
  for (std::size_t i = 0; i + 1 < arc.size(); ++i) segment_heading_.push_back(gamma_.heading(arc[i]));
  ego_dir_.resize(static_cast<std::size_t>(steps_));
}

void FrenetPlanner::reserve_forecasts(std::size_t forecasts) {
  forecast_begin_.reserve(forecasts);
  forecast_lo_.reserve(forecasts);
  forecast_hi_.reserve(forecasts);
  forecast_skip_m_.reserve(forecasts);
  forecast_touch_m_.reserve(forecasts);
  forecast_dir_.reserve(forecasts * static_cast<std::size_t>(steps_));
}

// The unit direction of each obstacle's predicted heading per step, once
// per cycle for all candidates: [forecast_begin_[o] + step].
void FrenetPlanner::fill_forecast_directions(std::span<const ObstacleForecast> obstacles) {
  forecast_begin_.clear();
  forecast_dir_.clear();
  forecast_lo_.clear();
  forecast_hi_.clear();
  forecast_skip_m_.clear();
  forecast_touch_m_.clear();
  for (const ObstacleForecast& o : obstacles) {
    forecast_begin_.push_back(forecast_dir_.size());
    const std::size_t n = std::min(static_cast<std::size_t>(steps_), o.centre.size());
    Vec2 lo = n > 0 ? o.centre[0] : Vec2::Zero(), hi = lo;
    for (std::size_t k = 0; k < n; ++k) {
      lo = lo.cwiseMin(o.centre[k]);
      hi = hi.cwiseMax(o.centre[k]);
    }
    forecast_lo_.push_back(lo);
    forecast_hi_.push_back(hi);
    forecast_skip_m_.push_back(skip_distance_m(o));
    // A forecast with a value that is not finite is never skipped: the
    // separating-axis test decides as before (it reports an overlap).
    forecast_touch_m_.push_back(finite_forecast(o, n)
                                    ? overlap_gap_m_ + 0.5 * std::hypot(o.length_m, o.width_m) + kTouchSlackM
                                    : std::numeric_limits<double>::infinity());
    for (std::size_t k = 0; k < n; ++k)
      forecast_dir_.emplace_back(std::cos(o.heading_rad[k]), std::sin(o.heading_rad[k]));
  }
}

// The distance between the bounding boxes of a candidate's and forecast
// o's centres beyond which o adds nothing to the cost (far_apart): the
// Gaussian's cut-off (kZeroProbabilityGapSigmas) or the overlap test's
// reach, whichever is larger, plus the boxes' reach and kFarSkipMarginM;
// 0: never skip.
double FrenetPlanner::skip_distance_m(const ObstacleForecast& o) const {
  const double sigma = cfg_.prediction_sigma_m;
  if (!(sigma > 0)) return 0;
  // The boxes' centres may be this close and still touch (aligned boxes'
  // half extents, as the cost's gap measures them).
  const double reach_m = std::hypot(0.5 * (o.length_m + cfg_.ego_length_m), 0.5 * (o.width_m + cfg_.ego_width_m));
  return std::max(kZeroProbabilityGapSigmas * sigma, overlap_gap_m_) + reach_m + kFarSkipMarginM;
}

// Steps: (1) the end speeds; (2) per end time x end offset x end speed, in
// that (sampling) order: the Frenet trajectory with its longitudinal limits,
// the world trajectory with curvature and yaw rate, the road, the cost, the
// hard collision check (each only when the ones before passed); (3) sorted
// by cost into feasible() and rejected(), with the fallback.
void FrenetPlanner::plan(const FrenetState& st, std::span<const ObstacleForecast> obstacles) {
  set_target_speeds(std::hypot(st.s_d, st.d_d));
  ego_dir_of_ = -1;  // a new cycle's candidates
  fill_forecast_directions(obstacles);
  int c = 0;
  for (const EndTimePowers& t_end : end_powers_)
    for (double d_end : cfg_.lateral_offsets_m)
      for (double v_end : speeds_) {
        sample(c, st, t_end, d_end, v_end);
        to_world(c);
        const std::size_t cc = static_cast<std::size_t>(c);
        cdrivable_[cc] = cdrivable_[cc] && kinematics_ok(c) && on_road(c);
        // The candidate's centres' box, once for the cost's and the hard check's shortcuts.
        const CentreBox box = cdrivable_[cc] ? centre_box(c) : CentreBox{};
        score(c, box, obstacles);
        cok_[cc] = cdrivable_[cc] && collision_free(c, box, obstacles);

        ++c;
      }
  store_sorted();
}

// Step 1: speed_count end speeds evenly from 0 to what max_accel_mps2 adds
// to the current speed in speed_reach_s (the reference's v + a_max / 2).
void FrenetPlanner::set_target_speeds(double v_now) {
  const double top = v_now + cfg_.max_accel_mps2 * cfg_.speed_reach_s;
  const int n = cfg_.speed_count;
  for (int i = 0; i < n; ++i) speeds_[static_cast<std::size_t>(i)] = n == 1 ? top : top * i / (n - 1);
}

// Step 2: candidate c reaching speed v_end and offset d_end at t_end:
// quartic s(t), quintic d(t), sampled every dt, with the longitudinal
// limits (|acceleration| <= max_accel_mps2, no reversing) and the jerks.
void FrenetPlanner::sample(int c, const FrenetState& st, const EndTimePowers& t_end, double d_end, double v_end) {
  const std::size_t cc = static_cast<std::size_t>(c);
  cv_end_[cc] = v_end;
  ct_end_[cc] = t_end.t;
  const Quartic lon(st.s, st.s_d, st.s_dd, v_end, t_end);
  const Quintic lat(st.d, st.d_d, st.d_dd, d_end, t_end);
  bool lon_ok = true;
  double jerk = 0, offset = 0;
  for (int k = 0; k < steps_; ++k) {
    const double t = k * dt_s_;
    FrenetState& f = cf_[at(c, k)];
    double jl, jd;
    lon.at(t, f.s, f.s_d, f.s_dd, jl);
    const bool held = t > lat.T;  // past the end time: the polynomial at T
    const std::size_t kk = static_cast<std::size_t>(k);
    lat.at(t, held ? t_end.t4 : step_pow4_[kk], held ? t_end.t5 : step_pow5_[kk], f.d, f.d_d, f.d_dd, jd);
    jerk += (cfg_.w_lat_jerk * jd * jd + cfg_.w_lon_jerk * jl * jl) * dt_s_;
    offset += f.d * f.d / steps_;
    if (std::fabs(f.s_dd) > cfg_.max_accel_mps2 + 1e-9 || f.s_d < -kSlowMps) lon_ok = false;
  }
  cjerk_[cc] = jerk + cfg_.w_distance * offset;
  cdrivable_[cc] = lon_ok;
}

// Step 2, the world trajectory: points on Γ at (s, d), heading from the
// path's and the Frenet velocity's (the path's while creeping), speed.
void FrenetPlanner::to_world(int c) {
  for (int k = 0; k < steps_; ++k) {
    const std::size_t i = at(c, k);
    const FrenetState& f = cf_[i];
    const std::size_t seg = segment_index(gamma_.arc_lengths(), f.s);
    const Vec2 p = gamma_.point_on_segment(seg, f.s, f.d);
    const double hp = segment_heading_[seg];
    cx_[i] = p.x();
    cy_[i] = p.y();
    // Without lateral speed (past the lateral end time it is exactly 0),
    // atan2(d_d, s_d) is that signed zero and hypot(s_d, d_d) is |s_d|: the
    // same values without the calls.
    const bool along = f.d_d == 0;
    ch_[i] = f.s_d > kSlowMps ? hp + (along ? f.d_d : std::atan2(f.d_d, f.s_d)) : (k > 0 ? ch_[i - 1] : hp);
    cv_[i] = std::max(0.0, along ? std::fabs(f.s_d) : std::hypot(f.s_d, f.d_d));
  }
}

// Step 2, the steering limits: curvature (heading change per metre, between
// samples far enough apart to measure it) at most max_curvature_1pm(), and
// the yaw rate, averaged over kYawWindowSteps, at most max_accel_mps2 /
// speed (lateral acceleration).
bool FrenetPlanner::kinematics_ok(int c) const {
  const double kappa_max = cfg_.max_curvature_1pm();
  for (int k = 1; k < steps_; ++k) {
    const std::size_t i = at(c, k);
    const double step = std::hypot(cx_[i] - cx_[i - 1], cy_[i] - cy_[i - 1]);
    if (step <= kMinCurvatureStepM) continue;
    const double turn = std::fabs(wrap_angle(ch_[i] - ch_[i - 1]));
    if (turn / step > kappa_max) return false;
  }
  if (!cfg_.check_yaw_rate) return true;
  for (int k = kYawWindowSteps; k < steps_; ++k) {
    const std::size_t i = at(c, k), j = at(c, k - kYawWindowSteps);
    const double turn = std::fabs(wrap_angle(ch_[i] - ch_[j]));
    const double v = 0.5 * (cv_[i] + cv_[j]);
    if (v > kSlowMps && turn / (kYawWindowSteps * dt_s_) * v > cfg_.max_accel_mps2) return false;
  }
  return true;
}

// Step 2, the road: a drivable lanelet holds every point (the lanes near
// the route first, then the whole network).
bool FrenetPlanner::on_road(int c) const {
  for (int k = 0; k < steps_; ++k)
    if (!drivable_at(Vec2(cx_[at(c, k)], cy_[at(c, k)]))) return false;
  return true;
}

bool FrenetPlanner::drivable_at(const Vec2& p) const {
  for (int l : road_lanes_) {
    const Lane& ln = net_.lane(l);
    if (ln.box.contains(p) && ln.contains(p)) return true;
  }
  // Inside the corridor road_lanes_ held every lane that could hold p.
  if (std::any_of(corridor_.begin(), corridor_.end(), [&](const Box2& b) { return b.contains(p); })) return false;
  for (int l : net_.lanes_at(p, road_query_))
    if (!net_.lane(l).walkable) return true;
  return false;
}

// Step 2, the cost: jerks and distance (from sample()), the end speed's
// squared difference to the desired speed (lower before a stop: PlannerStop), the summed collision probability
// with every predicted obstacle, and w_predicted_collision per step at which
// the ego box (grown by obstacle_margin_m) overlaps the predicted box of an
// obstacle that the hard check leaves out (the moving ones).
void FrenetPlanner::score(int c, const CentreBox& box, std::span<const ObstacleForecast> obstacles) {
  const std::size_t cc = static_cast<std::size_t>(c);
  double v_des = cfg_.desired_speed_mps;
  if (stop_.active) {
    const double left = std::max(0.0, stop_.s_stop_m - cf_[at(c, steps_ - 1)].s);
    // Brake toward the stop, but never below the average speed that still
    // arrives in time: when late, that floor lies above the desired speed.
    v_des = std::max(stop_.floor_mps, std::min(v_des, std::sqrt(2 * stop_.decel_mps2 * left)));
  }
  const double dv = cv_end_[cc] - v_des;
  const double len = box_length_m_, wid = box_width_m_, overlap_gap_m = overlap_gap_m_;
  double prob = 0;
  int overlaps = 0;
  if (cdrivable_[cc])
    for (std::size_t oi = 0; oi < obstacles.size(); ++oi) {
      const ObstacleForecast& o = obstacles[oi];
      if (far_apart(box, oi, forecast_skip_m_[oi])) continue;
      const Vec2* dir = forecast_dir_.data() + forecast_begin_[oi];
      const bool soft = !(o.speed_mps < cfg_.hard_check_below_mps);
      for (int k = 0; k < steps_ && k < static_cast<int>(o.centre.size()); ++k) {
        const std::size_t i = at(c, k), kk = static_cast<std::size_t>(k);
        const Vec2 rel = Vec2(cx_[i], cy_[i]) - o.centre[kk];
        const double ch = dir[kk].x(), sh = dir[kk].y();
        const double lx = std::fabs(ch * rel.x() + sh * rel.y()) - 0.5 * (o.length_m + cfg_.ego_length_m);
        const double ly = std::fabs(-sh * rel.x() + ch * rel.y()) - 0.5 * (o.width_m + cfg_.ego_width_m);
        // hypot(x, 0) is x exactly: most steps are beside or behind the box.
        const double gx = std::max(0.0, lx), gy = std::max(0.0, ly);
        // hypot is at least its larger side: past both thresholds this step
        // adds exp() == 0 and no overlap.
        const double least_m = std::max(gx, gy);
        if (least_m / cfg_.prediction_sigma_m >= kZeroProbabilityGapSigmas && !(least_m < overlap_gap_m)) continue;
        const double gap_m = gx == 0 ? gy : (gy == 0 ? gx : std::hypot(gx, gy));
        const double gap = gap_m / cfg_.prediction_sigma_m;
        if (!(gap >= kZeroProbabilityGapSigmas)) prob += std::exp(-0.5 * gap * gap);
        if (soft && gap_m < overlap_gap_m &&
            boxes_overlap(Vec2(cx_[i], cy_[i]), ego_directions(c)[kk], len, wid, o.centre[kk], dir[kk], o.length_m,
                          o.width_m))
          ++overlaps;
      }
    }
  const double late_s = cdrivable_[cc] ? goal_delay_s(c) : 0.0;
  ccost_[cc] = cjerk_[cc] + cfg_.w_velocity * dv * dv + cfg_.w_collision_probability * prob +
               cfg_.w_predicted_collision * overlaps + cfg_.w_goal_late * late_s * late_s;
}

// Step 2, the cost's goal term: how much later than stop_.deadline_s
// candidate c enters the goal region (at stop_.entry_m), past the horizon
// as time_to_cover has it; 0 without a deadline, when in time or when it
// meets the goal within the horizon; kGoalDelayCapS when it misses it.
double FrenetPlanner::goal_delay_s(int c) const {
  if (!stop_.active || !(stop_.deadline_s > 0) || !(cfg_.w_goal_late > 0)) return 0;
  if (goal_test_)
    for (int k = 0; k < steps_; ++k) {
      const std::size_t i = at(c, k);
      if (cf_[i].s >= stop_.entry_m - kGoalTestReachM && cf_[i].s <= stop_.exit_m + kGoalTestReachM &&
          goal_test_(k, Vec2(cx_[i], cy_[i]), ch_[i], cv_[i]))
        return 0;
    }
  const FrenetState& end = cf_[at(c, steps_ - 1)];
  // Left behind, or inside too fast for the goal's velocity interval: missed.
  if (end.s > stop_.exit_m || (end.s >= stop_.entry_m && end.s_d > stop_.entry_hi_mps)) return kGoalDelayCapS;
  for (int k = 0; k < steps_; ++k)
    if (cf_[at(c, k)].s >= stop_.entry_m) return std::max(0.0, k * dt_s_ - stop_.deadline_s);
  const double rest_s = time_to_cover(stop_.entry_m - end.s, end.s_d);
  return std::clamp((steps_ - 1) * dt_s_ + rest_s - stop_.deadline_s, 0.0, kGoalDelayCapS);
}

// The time (s) to cover distance_m from speed v_mps past the horizon,
// speeding up at the stop's comfortable rate to the speed the approach aims
// at (the desired speed, or the floor when late), then holding it: a slow
// candidate can still make up time later, so only a real delay counts.
double FrenetPlanner::time_to_cover(double distance_m, double v_mps) const {
  const double a = stop_.decel_mps2, v = std::max(0.0, v_mps);
  const double top = std::max({cfg_.desired_speed_mps, stop_.floor_mps, v});
  if (!(a > 0) || !(top > kSlowMps)) return kGoalDelayCapS;
  const double ramp_s = (top - v) / a, ramp_m = 0.5 * (v + top) * ramp_s;
  if (distance_m <= ramp_m) return (std::sqrt(v * v + 2 * a * distance_m) - v) / a;
  return ramp_s + (distance_m - ramp_m) / top;
}

// Step 2, the shortcuts of the cost and the hard check: the bounding box of
// candidate c's centres, once for all forecasts (plan() passes it to both).
FrenetPlanner::CentreBox FrenetPlanner::centre_box(int c) const {
  const std::size_t b = at(c, 0), e = b + static_cast<std::size_t>(steps_);
  const auto [x0, x1] = std::minmax_element(cx_.begin() + b, cx_.begin() + e);
  const auto [y0, y1] = std::minmax_element(cy_.begin() + b, cy_.begin() + e);
  return {*x0, *x1, *y0, *y1};
}

// Step 2, the shortcuts of the cost and the hard check: whether forecast
// oi's centres stay farther than need_m from the candidate's (their bounding
// boxes): for the cost forecast_skip_m_ (every step would add no
// probability and no overlap), for the hard check forecast_touch_m_. The
// squared distance decides where hypot did: both distances have far more
// slack (kFarSkipMarginM, kTouchSlackM) than their rounding differs.
bool FrenetPlanner::far_apart(const CentreBox& box, std::size_t oi, double need_m) const {
  if (!(need_m > 0)) return false;
  const Vec2 &lo = forecast_lo_[oi], &hi = forecast_hi_[oi];
  const double dx = std::max({0.0, lo.x() - box.x1, box.x0 - hi.x()});
  const double dy = std::max({0.0, lo.y() - box.y1, box.y0 - hi.y()});
  return dx * dx + dy * dy >= need_m * need_m;
}

// Step 2, the unit heading of candidate c per step, for the box tests of
// score() and collision_free(): computed once per candidate, when the first
// test needs it.
const Vec2* FrenetPlanner::ego_directions(int c) {
  if (ego_dir_of_ != c) {
    for (int k = 0; k < steps_; ++k)
      ego_dir_[static_cast<std::size_t>(k)] = Vec2(std::cos(ch_[at(c, k)]), std::sin(ch_[at(c, k)]));
    ego_dir_of_ = c;
  }
  return ego_dir_.data();
}

// Step 2, hard collisions: the ego box, grown by obstacle_margin_m, against
// the predicted box of each obstacle slower than hard_check_below_mps at the
// same step (as far as its forecast goes). Forecasts whose centres all stay
// beyond forecast_touch_m_, and steps whose centres do, cannot overlap and
// are skipped.
bool FrenetPlanner::collision_free(int c, const CentreBox& box, std::span<const ObstacleForecast> obstacles) {
  const double len = box_length_m_, wid = box_width_m_;
  for (std::size_t oi = 0; oi < obstacles.size(); ++oi) {
    const ObstacleForecast& o = obstacles[oi];
    if (!(o.speed_mps < cfg_.hard_check_below_mps)) continue;
    const double touch_m = forecast_touch_m_[oi];
    if (far_apart(box, oi, touch_m)) continue;
    const Vec2* ego_dir = ego_directions(c);
    const Vec2* dir = forecast_dir_.data() + forecast_begin_[oi];
    for (int k = 0; k < steps_ && k < static_cast<int>(o.centre.size()); ++k) {
      const std::size_t i = at(c, k), kk = static_cast<std::size_t>(k);
      const Vec2 p(cx_[i], cy_[i]);
      if ((p - o.centre[kk]).squaredNorm() > touch_m * touch_m) continue;  // circumscribed circles apart
      if (boxes_overlap(p, ego_dir[kk], len, wid, o.centre[kk], dir[kk], o.length_m, o.width_m)) return false;
    }
  }
  return true;
}

// Step 3: candidates in cost order (stable: ties keep the sampling order),
// split into feasible (with their Frenet states and costs) and rejected; the
// fallback is the drivable one of lowest end speed, then earliest end time.
void FrenetPlanner::store_sorted() {
  const int T = steps_;
  std::iota(order_.begin(), order_.end(), 0);
  // Ties keep the sampling order: the index breaks them (std::stable_sort's
  // order without its temporary buffer, an allocation per cycle).
  std::sort(order_.begin(), order_.end(), [&](int a, int b) {
    const double ca = ccost_[static_cast<std::size_t>(a)], cb = ccost_[static_cast<std::size_t>(b)];
    return ca < cb || (ca == cb && a < b);
  });
  int nf = 0;
  for (unsigned char ok : cok_) nf += ok ? 1 : 0;
  feasible_.resize(nf, T);
  rejected_.resize(candidates_ - nf, T);
  cost_.assign(static_cast<std::size_t>(nf), 0);
  frenet_.assign(static_cast<std::size_t>(nf) * T, {});
  int fi = 0, ri = 0, brake = -1;
  for (int o : order_) {
    const std::size_t oc = static_cast<std::size_t>(o);
    const bool ok = cok_[oc] != 0;
    TrajectoryBatch& b = ok ? feasible_ : rejected_;
    const int i = ok ? fi++ : ri++;
    for (int k = 0; k < T; ++k) {
      const std::size_t dst = static_cast<std::size_t>(i) * T + k, src = at(o, k);
      b.x[dst] = cx_[src];
      b.y[dst] = cy_[src];
      b.orientation_rad[dst] = ch_[src];
      b.velocity_mps[dst] = cv_[src];
      if (ok) frenet_[dst] = cf_[src];
    }
    if (ok) cost_[static_cast<std::size_t>(i)] = ccost_[oc];
    if (!cdrivable_[oc]) continue;
    const std::size_t bc = static_cast<std::size_t>(brake);
    if (brake < 0 || cv_end_[oc] < cv_end_[bc] || (cv_end_[oc] == cv_end_[bc] && ct_end_[oc] < ct_end_[bc])) brake = o;
  }
  store_fallback(brake);
}

// Step 3, fallback: a batch of one (none when nothing is drivable).
void FrenetPlanner::store_fallback(int brake) {
  const int T = steps_;
  fallback_.resize(brake >= 0 ? 1 : 0, T);
  fallback_frenet_.clear();
  if (brake < 0) return;
  for (int k = 0; k < T; ++k) {
    const std::size_t kk = static_cast<std::size_t>(k), src = at(brake, k);
    fallback_.x[kk] = cx_[src];
    fallback_.y[kk] = cy_[src];
    fallback_.orientation_rad[kk] = ch_[src];
    fallback_.velocity_mps[kk] = cv_[src];
    fallback_frenet_.push_back(cf_[src]);
  }
}

}  // namespace umbra
