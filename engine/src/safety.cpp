#include "umbra/safety.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>


#include "umbra/geometry.hpp"
#include "umbra/kernels/risk.hpp"

namespace umbra {
namespace {

using u64 = std::uint64_t;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Occluded regions examined per lanelet, from its downstream end: bounds the
// candidate buffer (the front regions are the critical ones).
constexpr int kMaxRegionsPerLane = 4;
// A car's mass from its footprint area (reference notes); tiny footprints
// would give nonsense, so it is floored here.
constexpr double kMinCarMassKg = 500.0;
// A pedestrian behind an obstacle stands this far inside the shadow beyond
// half its width, so that a cell-sized error of the silhouette does not put it in view.
constexpr double kShadowInsetM = 0.1;
// The reference path is sampled this densely for the area-of-interest test
// (a point's distance to it is then exact to a quarter of this).
constexpr double kPathSampleM = 0.5;

bool segments_cross(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d, double& t_ab, double& t_cd) {
  const Vec2 r = b - a, s = d - c;
  const double den = r.x() * s.y() - r.y() * s.x();
  if (std::fabs(den) < 1e-12) return false;
  const Vec2 q = c - a;
  t_ab = (q.x() * s.y() - q.y() * s.x()) / den;
  t_cd = (q.x() * r.y() - q.y() * r.x()) / den;
  return t_ab >= 0 && t_ab <= 1 && t_cd >= 0 && t_cd <= 1;
}

double mass_of(AgentType t, double length_m, double width_m, const SafetyConfig& c) {
  switch (t) {
    case AgentType::Pedestrian: return c.pedestrian_mass_kg;
    case AgentType::Bicycle: return c.bicycle_mass_kg;
    case AgentType::Motorcycle: return c.motorcycle_mass_kg;
    case AgentType::Bus: return c.bus_mass_kg;
    case AgentType::Truck: return c.truck_mass_kg;
    case AgentType::Car: break;
  }
  return std::max(kMinCarMassKg, -1333.5 + 526.9 * std::pow(length_m * width_m, 0.8));
}

bool protected_type(AgentType t) {
  return t == AgentType::Car || t == AgentType::Truck || t == AgentType::Bus;
}

}  // namespace

const char* to_string(AgentType t) {
  switch (t) {
    case AgentType::Pedestrian: return "pedestrian";
    case AgentType::Bicycle: return "bicycle";
    case AgentType::Car: return "car";
    case AgentType::Truck: return "truck";
    case AgentType::Bus: return "bus";
    case AgentType::Motorcycle: return "motorcycle";
  }
  return "car";
}

AgentType agent_type_of(ObstacleType t) {
  switch (t) {
    case ObstacleType::Pedestrian: return AgentType::Pedestrian;
    case ObstacleType::Bicycle: return AgentType::Bicycle;
    case ObstacleType::Truck: return AgentType::Truck;
    case ObstacleType::Bus: return AgentType::Bus;
    case ObstacleType::Motorcycle: return AgentType::Motorcycle;
    default: return AgentType::Car;
  }
}

struct SafetyModule::Impl {
  // A successor chain from a lanelet that crosses the reference path.
  struct Path {
    std::array<int, 3> lanes{-1, -1, -1};
    int n = 0;
    double cross_s = 0;        // along the chain from the start of its first lanelet (m)
    double cross_gamma_s = 0;  // along the reference path (m)
    CurvilinearFrame frame;    // the chain's centre line
  };
  struct Track {
    bool seen = false;
    bool lane_known = false;
    int last_step = 0;
    Observation last;
    int lane = -1;
    double s = 0, d = 0;
  };
  struct Candidate {
    double time_to_path_s;
    AgentType type;
    int lane, row, col;
    Vec2 position;
    double orientation_rad;
    double s, d;       // in the lanelet (vehicles)
    Vec2 target;       // pedestrians: the point of the path they walk to
  };

  CurvilinearFrame gamma;
  bool have_reference = false;
  std::vector<char> on_route;
  std::vector<Path> paths;
  std::vector<std::size_t> paths_begin;  // per lane, into paths
  std::vector<int> candidate_lanes, walkable_lanes;
  // Per cell of candidate and walkable lanes: the nearest point of the
  // reference path (arc length, distance) and the arc-length hull of the path
  // points within aoi_half_width_m (NaN: none, or not a relevant lane).
  std::vector<float> cell_gs, cell_gd, cell_lo, cell_hi;
  std::vector<Vec2> gpts;     // the reference path, densified
  std::vector<double> garc;   // arc length of each gpts vertex
  std::vector<int> straight_next;        // per lane: the successor with the least turn (-1: none)
  std::vector<Track> tracks;
  std::vector<Candidate> candidates;
  std::vector<u64> rowmask, acc;         // per-lane scratch: occluded cells in the area of interest
  std::vector<double> row_area;

  // Nearest vertex of the densified reference path to p (arc length,
  // distance) and the arc-length hull of the vertices within r. O(vertices).
  bool near_path(const Vec2& p, double r, double& s_near, double& dist, double& lo, double& hi) const {
    double best = 1e300;
    lo = 1e300;
    hi = -1e300;
    const double r2 = r * r;
    for (std::size_t i = 0; i < gpts.size(); ++i) {
      const double d2 = (gpts[i] - p).squaredNorm();
      if (d2 < best) {
        best = d2;
        s_near = garc[i];
      }
      if (d2 <= r2) {
        lo = std::min(lo, garc[i]);
        hi = std::max(hi, garc[i]);
      }
    }
    dist = std::sqrt(best);
    return hi >= lo;
  }

  // (lane, s) moved by `dist` along the straightest successors; past the last
  // lanelet the end is extrapolated along its tangent.
  Vec2 advance(const RoadNetwork& net, int lane, double s, double d, double dist, double& heading) const {
    s += dist;
    for (int hop = 0; hop < 64; ++hop) {
      const double len = net.lane(lane).length();
      const int nx = straight_next[static_cast<std::size_t>(lane)];
      if (s <= len || nx < 0) break;
      s -= len;
      lane = nx;
    }
    const Lane& l = net.lane(lane);
    const double len = l.length();
    if (s <= len) {
      heading = l.frame.heading(std::max(0.0, s));
      return l.frame.point(std::max(0.0, s), std::clamp(d, -l.frame.width(std::max(0.0, s)), l.frame.width(std::max(0.0, s))));
    }
    heading = l.frame.heading(len);
    return l.frame.point(len, 0.0) + (s - len) * l.frame.tangent(len);
  }
};

SafetyModule::SafetyModule(const GridEngine& engine, const SafetyConfig& cfg, double dt_s, std::size_t obstacle_slots)
    : eng_(engine), cfg_(cfg), dt_s_(dt_s), impl_(std::make_unique<Impl>()) {
  if (!(dt_s > 0) || !std::isfinite(dt_s)) throw std::invalid_argument("time step must be positive");
  if (!(cfg.horizon_s >= 0) || !std::isfinite(cfg.horizon_s)) throw std::invalid_argument("horizon_s must be >= 0");
  steps_ = static_cast<int>(std::lround(cfg.horizon_s / dt_s)) + 1;
  if (steps_ > kernels::kMaxRiskSteps)
    throw std::invalid_argument("horizon_s / dt exceeds " + std::to_string(kernels::kMaxRiskSteps - 1) + " steps");
  if (cfg.max_pedestrians < 0 || cfg.max_vehicles < 0 || cfg.max_tracked < 0 || cfg.max_predictions_per_agent < 1 ||
      cfg.max_trajectories < 1 || cfg.route_depth < 0 || cfg.route_depth > 2)
    throw std::invalid_argument("safety caps must be non-negative (route_depth <= 2, at least one prediction per agent and trajectory)");
  if (cfg.end_speed_factors.empty()) throw std::invalid_argument("end_speed_factors must not be empty");
  const RoadNetwork& net = eng_.network();
  Impl& m = *impl_;
  m.tracks.assign(obstacle_slots, {});
  m.straight_next.assign(net.size(), -1);
  for (const Lane& l : net.lanes()) {
    double best = 1e9;
    const double h = l.frame.heading(l.length());
    for (int s : l.successors) {
      const double turn = std::fabs(wrap_angle(net.lane(s).frame.heading(0.0) - h));
      if (turn < best) {
        best = turn;
        m.straight_next[static_cast<std::size_t>(l.index)] = s;
      }
    }
  }
  // Capacity for every agent and prediction the caps allow.
  const std::size_t agents = static_cast<std::size_t>(max_agents());
  agents_.reserve(agents);
  const std::size_t preds = agents * static_cast<std::size_t>(cfg.max_predictions_per_agent);
  const std::size_t ps = preds * static_cast<std::size_t>(steps_);
  for (auto* v : {&pred_.x, &pred_.y, &pred_.cos_h, &pred_.sin_h, &pred_.v, &pred_.var_xx, &pred_.var_xy, &pred_.var_yy})
    v->assign(ps, 0.0);
  pred_.mass_kg.assign(preds, 0.0);
  pred_.is_protected.assign(preds, 0);
  pred_.isotropic.assign(preds, 1);
  pred_.agent.assign(preds, -1);
  pred_.steps = steps_;
  assessor_ = std::make_unique<RiskAssessor>(cfg, engine.config().threads);
}

SafetyModule::~SafetyModule() = default;

int SafetyModule::max_agents() const { return cfg_.max_pedestrians + cfg_.max_vehicles + cfg_.max_tracked; }

void SafetyModule::set_reference(const CurvilinearFrame& gamma, const std::vector<int>& route_lanes) {
  const RoadNetwork& net = eng_.network();
  Impl& m = *impl_;
  m.gamma = gamma;
  m.have_reference = gamma.vertices().size() >= 2;
  m.on_route.assign(net.size(), 0);
  for (int l : route_lanes)
    if (l >= 0 && static_cast<std::size_t>(l) < net.size()) m.on_route[static_cast<std::size_t>(l)] = 1;
  m.paths.clear();
  m.paths_begin.assign(net.size() + 1, 0);
  m.candidate_lanes.clear();
  m.walkable_lanes.clear();
  const std::vector<Vec2>& gv = gamma.vertices();
  const std::vector<double>& gs = gamma.arc_lengths();
  // First crossing of a chain with the reference path: a geometric crossing
  // of the centre lines, or entering a lanelet of the route (a merge).
  auto crossing = [&](const std::vector<int>& chain, Impl::Path& out) {
    double offset = 0;
    for (std::size_t k = 0; k < chain.size(); ++k) {
      const Lane& l = net.lane(chain[k]);
      if (k > 0 && m.on_route[static_cast<std::size_t>(chain[k])]) {
        const auto f = gamma.project(l.frame.centre().front());
        if (!f) return false;
        out.n = static_cast<int>(k);
        out.cross_s = offset;
        out.cross_gamma_s = f->s;
        return true;
      }
      const std::vector<Vec2>& c = l.frame.centre();
      const std::vector<double>& cs = l.frame.arc_lengths();
      for (std::size_t i = 0; i + 1 < c.size(); ++i)
        for (std::size_t j = 0; j + 1 < gv.size(); ++j) {
          double ta, tb;
          if (segments_cross(c[i], c[i + 1], gv[j], gv[j + 1], ta, tb)) {
            out.n = static_cast<int>(k) + 1;
            out.cross_s = offset + cs[i] + ta * (cs[i + 1] - cs[i]);
            out.cross_gamma_s = gs[j] + tb * (gs[j + 1] - gs[j]);
            return true;
          }
        }
      offset += l.length();
    }
    return false;
  };
  std::vector<int> chain;
  for (const Lane& l : net.lanes()) {
    m.paths_begin[static_cast<std::size_t>(l.index)] = m.paths.size();
    if (!m.have_reference || l.walkable || m.on_route[static_cast<std::size_t>(l.index)]) continue;
    // Every successor chain of depth <= route_depth, as leaves of a DFS.
    std::vector<std::vector<int>> leaves;
    std::vector<std::vector<int>> stack{{l.index}};
    while (!stack.empty()) {
      chain = stack.back();
      stack.pop_back();
      const Lane& last = net.lane(chain.back());
      if (static_cast<int>(chain.size()) > cfg_.route_depth || last.successors.empty()) {
        leaves.push_back(chain);
        continue;
      }
      for (auto it = last.successors.rbegin(); it != last.successors.rend(); ++it) {
        if (std::find(chain.begin(), chain.end(), *it) != chain.end()) continue;  // a loop
        std::vector<int> next = chain;
        next.push_back(*it);
        stack.push_back(std::move(next));
      }
    }
    const std::size_t first = m.paths.size();
    for (const std::vector<int>& leaf : leaves) {
      Impl::Path p;
      if (!crossing(leaf, p)) continue;
      for (int k = 0; k < p.n; ++k) p.lanes[static_cast<std::size_t>(k)] = leaf[static_cast<std::size_t>(k)];
      bool dup = false;
      for (std::size_t q = first; q < m.paths.size(); ++q)
        dup = dup || (m.paths[q].lanes == p.lanes && m.paths[q].n == p.n);
      if (dup) continue;
      std::vector<Vec2> pts;
      for (int k = 0; k < p.n; ++k) {
        const auto& c = net.lane(p.lanes[static_cast<std::size_t>(k)]).frame.centre();
        pts.insert(pts.end(), c.begin() + (k > 0 && !pts.empty() ? 1 : 0), c.end());
      }
      try {
        p.frame = CurvilinearFrame(pts);
      } catch (const std::invalid_argument&) {
        continue;
      }
      m.paths.push_back(std::move(p));
    }
    std::sort(m.paths.begin() + static_cast<std::ptrdiff_t>(first), m.paths.end(),
              [](const Impl::Path& a, const Impl::Path& b) { return a.cross_s < b.cross_s; });
    if (m.paths.size() > first) m.candidate_lanes.push_back(l.index);
  }
  m.paths_begin[net.size()] = m.paths.size();
  for (const Lane& l : net.lanes())
    if (l.walkable && m.have_reference) m.walkable_lanes.push_back(l.index);
  // Each relevant cell's place along the reference path.
  m.gpts = m.have_reference ? densify(gamma.vertices(), kPathSampleM) : std::vector<Vec2>{};
  m.garc.assign(m.gpts.size(), 0.0);
  for (std::size_t i = 1; i < m.gpts.size(); ++i) m.garc[i] = m.garc[i - 1] + (m.gpts[i] - m.gpts[i - 1]).norm();
  for (auto* v : {&m.cell_gs, &m.cell_gd, &m.cell_lo, &m.cell_hi})
    v->assign(eng_.cell_count(), std::numeric_limits<float>::quiet_NaN());
  std::size_t max_words = 1;
  int max_rows = 1;
  auto project_cells = [&](int lane) {
    const LaneGrid& g = eng_.grids()[static_cast<std::size_t>(lane)];
    max_words = std::max(max_words, static_cast<std::size_t>(g.words));
    max_rows = std::max(max_rows, g.rows);
    const Vec2 o = eng_.origin();
    for (std::size_t c = g.cell0; c < g.cell0 + g.cells(); ++c) {
      const Vec2 p(eng_.cell_x()[c] + o.x(), eng_.cell_y()[c] + o.y());
      double sn, dist, lo, hi;
      if (m.near_path(p, cfg_.aoi_half_width_m, sn, dist, lo, hi)) {
        m.cell_gs[c] = static_cast<float>(sn);
        m.cell_gd[c] = static_cast<float>(dist);
        m.cell_lo[c] = static_cast<float>(lo);
        m.cell_hi[c] = static_cast<float>(hi);
      }
    }
  };
  for (int l : m.candidate_lanes) project_cells(l);
  for (int l : m.walkable_lanes) project_cells(l);
  m.rowmask.assign(static_cast<std::size_t>(max_rows) * max_words, 0);
  m.acc.assign(max_words, 0);
  m.row_area.assign(static_cast<std::size_t>(max_rows), 0.0);
  const std::size_t cand = m.candidate_lanes.size() * kMaxRegionsPerLane * 3 + m.walkable_lanes.size() +
                           m.tracks.size() + 1;
  m.candidates.clear();
  m.candidates.reserve(cand);
}

void SafetyModule::update(int step, const EgoState& ego, std::span<const Observation> observations) {
  const RoadNetwork& net = eng_.network();
  Impl& m = *impl_;
  agents_.clear();
  pred_.count = 0;
  phantoms_ = tracked_ = 0;
  m.candidates.clear();
  const int T = steps_;
  auto variance = [&](double k) { return cfg_.variance0_m2 * std::pow(cfg_.variance_growth_per_step, k); };
  // Appends one prediction of agent `a` (its index), filled by pos(t).
  auto add_prediction = [&](int a, auto&& pos) {
    const Agent& ag = agents_[static_cast<std::size_t>(a)];
    const int j = pred_.count++;
    const std::size_t o = static_cast<std::size_t>(j) * static_cast<std::size_t>(T);
    for (int t = 0; t < T; ++t) {
      double heading = 0, v = 0, var = 0;
      const Vec2 p = pos(t, heading, v, var);
      const std::size_t k = o + static_cast<std::size_t>(t);
      pred_.x[k] = p.x();
      pred_.y[k] = p.y();
      pred_.cos_h[k] = std::cos(heading);
      pred_.sin_h[k] = std::sin(heading);
      pred_.v[k] = v;
      pred_.var_xx[k] = pred_.var_yy[k] = var;
      pred_.var_xy[k] = 0.0;
    }
    const std::size_t jj = static_cast<std::size_t>(j);
    pred_.mass_kg[jj] = mass_of(ag.type, ag.length_m, ag.width_m, cfg_);
    pred_.is_protected[jj] = protected_type(ag.type);
    pred_.isotropic[jj] = 1;
    pred_.agent[jj] = a;
    agents_[static_cast<std::size_t>(a)].predictions++;
  };

  // 1. Obstacles out of sight.
  for (const Observation& ob : observations) {
    if (ob.slot < 0 || static_cast<std::size_t>(ob.slot) >= m.tracks.size()) continue;
    Impl::Track& tr = m.tracks[static_cast<std::size_t>(ob.slot)];
    const bool finite = std::isfinite(ob.position.x()) && std::isfinite(ob.position.y()) &&
                        std::isfinite(ob.orientation_rad) && std::isfinite(ob.velocity_mps);
    if (ob.visible && finite) {
      tr.seen = true;
      tr.lane_known = false;
      tr.last_step = step;
      tr.last = ob;
      continue;
    }
    if (!tr.seen || tr.last.is_static) continue;
    const double unseen = (step - tr.last_step) * dt_s_;
    if (unseen > cfg_.track_timeout_s + 1e-9 || unseen < 0) {
      tr.seen = false;
      continue;
    }
    if (static_cast<int>(agents_.size()) >= max_agents() || tracked_ >= cfg_.max_tracked) continue;
    const Observation& last = tr.last;
    const bool follows_lane = last.type != AgentType::Pedestrian;
    if (follows_lane && !tr.lane_known) {
      // Once per disappearance: the lanelet it drove on (holds it, heading within 90 deg, least |d|).
      tr.lane_known = true;
      tr.lane = -1;
      double best = 1e9;
      for (const Lane& l : net.lanes()) {
        if (!l.box.contains(last.position) || l.walkable || !l.contains(last.position)) continue;
        const auto f = l.frame.project(last.position);
        if (!f) continue;
        if (std::cos(wrap_angle(l.frame.heading(f->s) - last.orientation_rad)) < 0) continue;
        if (std::fabs(f->d) < best) {
          best = std::fabs(f->d);
          tr.lane = l.index;
          tr.s = f->s;
          tr.d = f->d;
        }
      }
    }
    Agent a;
    a.id = static_cast<std::uint64_t>(last.id);
    a.type = last.type;
    a.phantom = false;
    a.velocity_mps = last.velocity_mps;
    a.length_m = last.length_m;
    a.width_m = last.width_m;
    a.unseen_s = unseen;
    a.lane = follows_lane ? tr.lane : -1;
    const double k0 = unseen / dt_s_;
    auto where = [&](double t_s, double& heading) -> Vec2 {
      if (a.lane >= 0) return m.advance(net, a.lane, tr.s, tr.d, last.velocity_mps * t_s, heading);
      heading = last.orientation_rad;
      return last.position + last.velocity_mps * t_s * Vec2(std::cos(heading), std::sin(heading));
    };
    double h0 = 0;
    a.position = where(unseen, h0);
    a.orientation_rad = h0;
    a.first_prediction = pred_.count;
    agents_.push_back(a);
    ++tracked_;
    add_prediction(static_cast<int>(agents_.size()) - 1, [&](int t, double& heading, double& v, double& var) {
      v = last.velocity_mps;
      var = variance(k0 + t);
      return where(unseen + t * dt_s_, heading);
    });
  }

  // 2. Phantoms, only with a reference path.
  if (!m.have_reference) return;
  const auto fe = m.gamma.project(ego.position);
  const double s_ego = fe ? fe->s : 0.0;
  aoi_s0_ = s_ego;
  aoi_s1_ = s_ego + std::max(cfg_.aoi_time_s * std::max(0.0, ego.velocity_mps), cfg_.aoi_min_length_m);
  const float s0 = static_cast<float>(aoi_s0_), s1 = static_cast<float>(aoi_s1_);
  const std::span<const u64> occ = eng_.occluded_bits();
  const std::span<const float> area = eng_.cell_area();
  // Within aoi_half_width_m of the path between s0 and s1 (false for NaN).
  auto in_aoi = [&](std::size_t c) { return m.cell_hi[c] >= s0 && m.cell_lo[c] <= s1; };
  // Row masks of lane g: occluded cells in the area of interest; returns the total area.
  auto build_masks = [&](const LaneGrid& g) {
    double total = 0;
    for (int r = 0; r < g.rows; ++r) {
      double ra = 0;
      for (int w = 0; w < g.words; ++w) {
        const std::size_t wi = g.word0 + static_cast<std::size_t>(r) * g.words + w;
        u64 x = occ[wi], keep = 0;
        while (x) {
          const int b = std::countr_zero(x);
          x &= x - 1;
          const std::size_t c = g.cell0 + static_cast<std::size_t>(r) * g.cols + static_cast<std::size_t>(w * 64 + b);
          if (in_aoi(c)) {
            keep |= u64{1} << b;
            ra += area[c];
          }
        }
        m.rowmask[static_cast<std::size_t>(r) * g.words + w] = keep;
      }
      m.row_area[static_cast<std::size_t>(r)] = ra;
      total += ra;
    }
    return total;
  };
  auto row_any = [&](const LaneGrid& g, int r) {
    for (int w = 0; w < g.words; ++w)
      if (m.rowmask[static_cast<std::size_t>(r) * g.words + w]) return true;
    return false;
  };
  // acc = AND of the row masks of rows [lo, hi]: cells occluded along a footprint's whole length.
  auto and_rows = [&](const LaneGrid& g, int lo, int hi) {
    for (int w = 0; w < g.words; ++w) {
      u64 a = ~u64{0};
      for (int q = lo; q <= hi; ++q) a &= m.rowmask[static_cast<std::size_t>(q) * g.words + w];
      m.acc[static_cast<std::size_t>(w)] = a;
    }
  };
  auto touches_visible = [&](const Vec2& c, double h, double l, double w) {
    for (const Observation& ob : observations)
      if (ob.visible && boxes_overlap(c, h, l, w, ob.position, ob.orientation_rad, ob.length_m, ob.width_m))
        return true;
    return false;
  };
  // The front fit of an fl x fw rectangle in rows [lo, hi] of lane g, scanning
  // upstream from hi; `right`: the rightmost columns, else nearest the centre.
  auto fit = [&](const LaneGrid& g, int lo, int hi, double fl, double fw, bool right, Impl::Candidate& out) {
    const Lane& lane = net.lane(g.lane);
    const int nl = std::max(1, static_cast<int>(std::ceil(fl / g.ds_m - 1e-9)));
    for (int r = hi; r - nl + 1 >= lo; --r) {
      and_rows(g, r - nl + 1, r);
      const double sc = (r + 1 - 0.5 * nl) * g.ds_m;
      const double col_w = 2.0 * lane.frame.width(sc) / g.cols;
      const int nw = std::max(1, static_cast<int>(std::ceil(fw / col_w - 1e-9)));
      if (nw > g.cols) return false;
      int run = 0, best_c = -1;
      double best_off = 1e9;
      for (int c = 0; c < g.cols; ++c) {
        run = (m.acc[static_cast<std::size_t>(c / 64)] >> (c % 64) & 1u) ? run + 1 : 0;
        if (run < nw) continue;
        const int start = c - nw + 1;
        const double off = std::fabs(start + 0.5 * nw - 0.5 * g.cols);
        if (right) {
          best_c = start;
          break;
        }
        if (off < best_off) {
          best_off = off;
          best_c = start;
        }
      }
      if (best_c < 0) continue;
      const double dc = (2.0 * (best_c + 0.5 * nw) / g.cols - 1.0) * lane.frame.width(sc);
      const Vec2 p = lane.frame.point(sc, dc);
      const double h = lane.frame.heading(sc);
      if (touches_visible(p, h, fl, fw)) continue;
      out.lane = g.lane;
      out.row = r;
      out.col = best_c;
      out.position = p;
      out.orientation_rad = h;
      out.s = sc;
      out.d = dc;
      return true;
    }
    return false;
  };
  struct Kind {
    bool on;
    AgentType type;
    const PhantomClass* cls;
    bool right;
  };
  const Kind kinds[3] = {{cfg_.spawn_cars, AgentType::Car, &cfg_.car, false},
                         {cfg_.spawn_bicycles, AgentType::Bicycle, &cfg_.bicycle, true},
                         {cfg_.spawn_trucks, AgentType::Truck, &cfg_.truck, false}};
  const std::span<const LaneGrid> grids = eng_.grids();
  if (cfg_.max_vehicles > 0)
    for (int li : m.candidate_lanes) {
      const LaneGrid& g = grids[static_cast<std::size_t>(li)];
      // Paths from here whose crossing lies in the area of interest.
      double first_cross = -1;
      for (std::size_t p = m.paths_begin[static_cast<std::size_t>(li)]; p < m.paths_begin[static_cast<std::size_t>(li) + 1]; ++p)
        if (m.paths[p].cross_gamma_s >= aoi_s0_ && m.paths[p].cross_gamma_s <= aoi_s1_) {
          first_cross = m.paths[p].cross_s;
          break;
        }
      if (first_cross < 0) continue;
      if (build_masks(g) < cfg_.min_occluded_area_m2) continue;
      int r = g.rows - 1, regions = 0;
      while (r >= 0 && regions < kMaxRegionsPerLane) {
        while (r >= 0 && !row_any(g, r)) --r;
        if (r < 0) break;
        const int hi = r;
        double reg_area = 0;
        while (r >= 0 && row_any(g, r)) reg_area += m.row_area[static_cast<std::size_t>(r--)];
        const int lo = r + 1;
        ++regions;
        if (reg_area < cfg_.min_occluded_area_m2) continue;
        // A region running into a successor that is itself a candidate with
        // occluded cells at its start belongs to that successor's front.
        if (hi == g.rows - 1) {
          bool continues = false;
          for (int sx : net.lane(li).successors) {
            if (!std::binary_search(m.candidate_lanes.begin(), m.candidate_lanes.end(), sx)) continue;
            const LaneGrid& sg = grids[static_cast<std::size_t>(sx)];
            for (int w = 0; w < sg.words && !continues; ++w) {
              u64 x = occ[sg.word0 + static_cast<std::size_t>(w)];
              while (x && !continues) {
                const int b = std::countr_zero(x);
                x &= x - 1;
                continues = in_aoi(sg.cell0 + static_cast<std::size_t>(w * 64 + b));
              }
            }
          }
          if (continues) continue;
        }
        for (const Kind& k : kinds) {
          if (!k.on || reg_area < k.cls->min_area_m2) continue;
          Impl::Candidate c{};
          c.type = k.type;
          if (!fit(g, lo, hi, k.cls->fit_length_m, k.cls->fit_width_m, k.right, c)) continue;
          // Time to the nearest crossing ahead of the phantom's front.
          double best = -1;
          for (std::size_t p = m.paths_begin[static_cast<std::size_t>(li)]; p < m.paths_begin[static_cast<std::size_t>(li) + 1]; ++p) {
            const auto& path = m.paths[p];
            if (path.cross_gamma_s < aoi_s0_ || path.cross_gamma_s > aoi_s1_) continue;
            const double gap = path.cross_s - (c.s + 0.5 * k.cls->length_m);
            if (gap > -0.5 * k.cls->length_m && (best < 0 || gap < best)) best = std::max(0.0, gap);
          }
          if (best < 0) continue;
          c.time_to_path_s = best / k.cls->speed_mps;
          m.candidates.push_back(c);
        }
      }
    }
  // Pedestrians on walkable lanelets: the fitting occluded cell nearest the path.
  if (cfg_.max_pedestrians > 0) {
    const double pl = std::max(cfg_.pedestrian_length_m, cfg_.pedestrian_width_m);
    for (int li : m.walkable_lanes) {
      const LaneGrid& g = grids[static_cast<std::size_t>(li)];
      if (build_masks(g) < cfg_.min_occluded_area_m2) continue;
      const Lane& lane = net.lane(li);
      const int nl = std::max(1, static_cast<int>(std::ceil(pl / g.ds_m - 1e-9)));
      Impl::Candidate best{};
      best.time_to_path_s = 1e300;
      for (int r = nl - 1; r < g.rows; ++r) {
        and_rows(g, r - nl + 1, r);
        const double sc = (r + 1 - 0.5 * nl) * g.ds_m;
        const double col_w = 2.0 * lane.frame.width(sc) / g.cols;
        const int nw = std::max(1, static_cast<int>(std::ceil(pl / col_w - 1e-9)));
        int run = 0;
        for (int c = 0; c < g.cols; ++c) {
          run = (m.acc[static_cast<std::size_t>(c / 64)] >> (c % 64) & 1u) ? run + 1 : 0;
          if (run < nw) continue;
          const int start = c - nw + 1;
          const int mid_r = r - nl / 2, mid_c = start + nw / 2;
          const std::size_t cell = g.cell0 + static_cast<std::size_t>(mid_r) * g.cols + static_cast<std::size_t>(mid_c);
          if (!in_aoi(cell)) continue;
          const double dc = (2.0 * (start + 0.5 * nw) / g.cols - 1.0) * lane.frame.width(sc);
          const Vec2 p = lane.frame.point(sc, dc);
          const Vec2 target = m.gamma.point(std::clamp(static_cast<double>(m.cell_gs[cell]), aoi_s0_, aoi_s1_), 0.0);
          const double t = (target - p).norm() / cfg_.pedestrian_speed_mps;
          if (!(t < best.time_to_path_s)) continue;
          if (touches_visible(p, 0.0, pl, pl)) continue;
          best.time_to_path_s = t;
          best.type = AgentType::Pedestrian;
          best.lane = li;
          best.row = r;
          best.col = start;
          best.position = p;
          best.target = target;
        }
      }
      if (best.lane == li && best.time_to_path_s < 1e300) m.candidates.push_back(best);
    }
    // Behind visible static obstacles near the ego: just outside the silhouette corner nearer the path.
    for (const Observation& ob : observations) {
      if (!ob.visible || !ob.is_static || (ob.position - ego.position).norm() > cfg_.pedestrian_obstacle_range_m)
        continue;
      const Vec2 u(std::cos(ob.orientation_rad), std::sin(ob.orientation_rad)), v(-u.y(), u.x());
      const Vec2 to_c = (ob.position - ego.position).normalized();
      Vec2 lo_corner = ob.position, hi_corner = ob.position;
      double lo_a = 1e9, hi_a = -1e9;
      for (int k = 0; k < 4; ++k) {
        const Vec2 corner = ob.position + (k & 1 ? 0.5 : -0.5) * ob.length_m * u + (k & 2 ? 0.5 : -0.5) * ob.width_m * v;
        const Vec2 rel = corner - ego.position;
        const double ang = std::atan2(to_c.x() * rel.y() - to_c.y() * rel.x(), to_c.dot(rel));
        if (ang < lo_a) { lo_a = ang; lo_corner = corner; }
        if (ang > hi_a) { hi_a = ang; hi_corner = corner; }
      }
      Impl::Candidate best{};
      best.time_to_path_s = 1e300;
      const Vec2 corners[2] = {lo_corner, hi_corner};
      for (int ci = 0; ci < 2; ++ci) {
        const Vec2& corner = corners[ci];
        // Past the corner along the sight line, then sideways into the shadow
        // (a silhouette ray only grazes the obstacle, so this stays outside it).
        const Vec2 radial = (corner - ego.position).normalized();
        Vec2 side(-radial.y(), radial.x());
        if (side.dot(ob.position - corner) < 0) side = -side;
        const Vec2 p = corner + cfg_.pedestrian_offset_m * radial +
                       (0.5 * cfg_.pedestrian_width_m + kShadowInsetM) * side;
        if (eng_.point_visible(p)) continue;
        double sn, dist, lo, hi;
        if (!m.near_path(p, cfg_.aoi_half_width_m, sn, dist, lo, hi) || hi < aoi_s0_ || lo > aoi_s1_) continue;
        const Vec2 target = m.gamma.point(std::clamp(sn, aoi_s0_, aoi_s1_), 0.0);
        const double t = (target - p).norm() / cfg_.pedestrian_speed_mps;
        if (!(t < best.time_to_path_s)) continue;
        if (touches_visible(p, 0.0, cfg_.pedestrian_length_m, cfg_.pedestrian_width_m)) continue;
        best.time_to_path_s = t;
        best.type = AgentType::Pedestrian;
        best.lane = -1;
        best.row = ob.slot;
        best.col = ci;
        best.position = p;
        best.target = target;
      }
      if (best.time_to_path_s < 1e300) m.candidates.push_back(best);
    }
  }
  // Rank: soonest at the path first; ties by type, place (deterministic).
  std::sort(m.candidates.begin(), m.candidates.end(), [](const Impl::Candidate& a, const Impl::Candidate& b) {
    if (a.time_to_path_s != b.time_to_path_s) return a.time_to_path_s < b.time_to_path_s;
    if (a.type != b.type) return a.type < b.type;
    if (a.lane != b.lane) return a.lane < b.lane;
    if (a.row != b.row) return a.row < b.row;
    return a.col < b.col;
  });
  int peds = 0, vehicles = 0;
  for (const Impl::Candidate& c : m.candidates) {
    const bool ped = c.type == AgentType::Pedestrian;
    if (ped ? peds >= cfg_.max_pedestrians : vehicles >= cfg_.max_vehicles) continue;
    if (static_cast<int>(agents_.size()) >= max_agents()) break;
    (ped ? peds : vehicles)++;
    Agent a;
    a.type = c.type;
    a.phantom = true;
    a.position = c.position;
    a.lane = c.lane;
    a.time_to_path_s = c.time_to_path_s;
    // Same place, same id: lane (or obstacle slot) | row | column | type.
    a.id = (std::uint64_t{1} << 63) | (static_cast<std::uint64_t>(c.lane + 1) << 40) |
           (static_cast<std::uint64_t>(c.row & 0xFFFFF) << 20) | (static_cast<std::uint64_t>(c.col & 0xFFFF) << 4) |
           static_cast<std::uint64_t>(c.type);
    a.first_prediction = pred_.count;
    if (ped) {
      const Vec2 dir = (c.target - c.position).norm() > 1e-9 ? (c.target - c.position).normalized() : Vec2(1, 0);
      a.orientation_rad = std::atan2(dir.y(), dir.x());
      a.velocity_mps = cfg_.pedestrian_speed_mps;
      a.length_m = cfg_.pedestrian_length_m;
      a.width_m = cfg_.pedestrian_width_m;
      agents_.push_back(a);
      ++phantoms_;
      add_prediction(static_cast<int>(agents_.size()) - 1, [&](int t, double& heading, double& v, double& var) {
        heading = a.orientation_rad;
        v = a.velocity_mps;
        var = variance(t);
        return Vec2(c.position + a.velocity_mps * t * dt_s_ * dir);
      });
      continue;
    }
    const PhantomClass& cls = c.type == AgentType::Car ? cfg_.car : c.type == AgentType::Bicycle ? cfg_.bicycle : cfg_.truck;
    a.orientation_rad = c.orientation_rad;
    a.velocity_mps = cls.speed_mps;
    a.length_m = cls.length_m;
    a.width_m = cls.width_m;
    agents_.push_back(a);
    ++phantoms_;
    const int ai = static_cast<int>(agents_.size()) - 1;
    const double v0 = cls.speed_mps, horizon = std::max(cfg_.horizon_s, 1e-9);
    for (std::size_t p = m.paths_begin[static_cast<std::size_t>(c.lane)];
         p < m.paths_begin[static_cast<std::size_t>(c.lane) + 1] &&
         agents_[static_cast<std::size_t>(ai)].predictions < cfg_.max_predictions_per_agent;
         ++p) {
      const Impl::Path& path = m.paths[p];
      if (path.cross_s < c.s) continue;  // already past this crossing
      for (double f : cfg_.end_speed_factors) {
        if (agents_[static_cast<std::size_t>(ai)].predictions >= cfg_.max_predictions_per_agent) break;
        const double acc = (f * v0 - v0) / horizon;
        add_prediction(ai, [&](int t, double& heading, double& v, double& var) {
          const double ts = t * dt_s_;
          v = std::max(0.0, v0 + acc * ts);
          const double s = c.s + v0 * ts + 0.5 * acc * ts * ts;
          heading = path.frame.heading(s);
          var = variance(t);
          return path.frame.point(s, c.d);
        });
      }
    }
  }
}

void scenario_observations(const Scenario& sc, int step, const GridEngine& eng, std::vector<Observation>& out) {
  if (out.size() != sc.obstacles.size()) out.resize(sc.obstacles.size());
  const std::vector<char>& vis = eng.visible_obstacle();
  for (std::size_t k = 0; k < sc.obstacles.size(); ++k) {
    const Obstacle& o = sc.obstacles[k];
    Observation& ob = out[k];
    ob.slot = static_cast<int>(k);
    ob.id = o.id;
    ob.type = agent_type_of(o.type);
    ob.is_static = o.role != ObstacleRole::Dynamic;
    const auto pose = o.pose_at(step);
    ob.visible = pose && k < vis.size() && vis[k];
    if (pose) {
      ob.position = pose->position;
      ob.orientation_rad = pose->orientation_rad;
      ob.velocity_mps = pose->velocity_mps;
    }
    ob.length_m = ob.width_m = 0;
    if (!o.shape.empty()) {
      const ShapePrimitive& p = o.shape.front();
      if (p.kind == ShapePrimitive::Kind::Rectangle) {
        ob.length_m = p.length_m;
        ob.width_m = p.width_m;
      } else if (p.kind == ShapePrimitive::Kind::Circle) {
        ob.length_m = ob.width_m = 2 * p.radius_m;
      } else {
        double lx = 1e300, hx = -1e300, ly = 1e300, hy = -1e300;
        for (const Vec2& q : p.points) {
          lx = std::min(lx, q.x());
          hx = std::max(hx, q.x());
          ly = std::min(ly, q.y());
          hy = std::max(hy, q.y());
        }
        if (!p.points.empty() && pose) {
          // The box of the outline, centred (polygons are given in the obstacle's frame).
          ob.length_m = hx - lx;
          ob.width_m = hy - ly;
          const Vec2 mid(0.5 * (lx + hx), 0.5 * (ly + hy));
          const double c = std::cos(pose->orientation_rad), s = std::sin(pose->orientation_rad);
          ob.position += Vec2(c * mid.x() - s * mid.y(), s * mid.x() + c * mid.y());
        }
      }
    }
  }
}

}  // namespace umbra
