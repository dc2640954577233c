#include "umbra/safety.hpp"

#include "safety_impl.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "umbra/geometry.hpp"
#include "umbra/kernels/risk.hpp"
#include "umbra/route.hpp"

namespace umbra {
namespace {
using safety_detail::phantom_id;

using u64 = std::uint64_t;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Vehicle candidates per candidate lane at most (phantom_vehicles.cpp's
// regions per lane x classes): sizes the candidate buffer.
constexpr int kMaxVehicleCandidatesPerLane = 4 * 3;
// A car's mass from its footprint area (reference notes); tiny footprints
// would give nonsense, so it is floored here.
constexpr double kMinCarMassKg = 500.0;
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

bool protected_type(AgentType t) { return t == AgentType::Car || t == AgentType::Truck || t == AgentType::Bus; }

// Predictions: the position variance after k steps.
double prediction_variance(const SafetyConfig& cfg, double k) {
  return cfg.variance0_m2 * std::pow(cfg.variance_growth_per_step, k);
}

// Constructor, first check: the time step and the horizon; returns the horizon's steps.
int checked_horizon_steps(const SafetyConfig& cfg, double dt_s) {
  if (!(dt_s > 0) || !std::isfinite(dt_s)) throw std::invalid_argument("time step must be positive");
  if (!(cfg.horizon_s >= 0) || !std::isfinite(cfg.horizon_s)) throw std::invalid_argument("horizon_s must be >= 0");
  const int steps = static_cast<int>(std::lround(cfg.horizon_s / dt_s)) + 1;
  if (steps > kernels::kMaxRiskSteps)
    throw std::invalid_argument("horizon_s / dt exceeds " + std::to_string(kernels::kMaxRiskSteps - 1) + " steps");
  return steps;
}

// Constructor, second check: the caps and the end speed factors.
void check_caps(const SafetyConfig& cfg) {
  if (cfg.max_pedestrians < 0 || cfg.max_vehicles < 0 || cfg.max_tracked < 0 || cfg.max_predictions_per_agent < 1 ||
      cfg.max_trajectories < 1 || cfg.route_depth < 0 || cfg.route_depth > 2)
    throw std::invalid_argument(
        "safety caps must be non-negative (route_depth <= 2, at least one prediction per agent and trajectory)");
  if (cfg.end_speed_factors.empty()) throw std::invalid_argument("end_speed_factors must not be empty");
}

// set_reference(), one lanelet: every successor chain from it of depth <=
// route_depth, as leaves of a DFS.
std::vector<std::vector<int>> successor_chains(const RoadNetwork& net, int lane, int route_depth) {
  std::vector<std::vector<int>> leaves;
  std::vector<std::vector<int>> stack{{lane}};
  std::vector<int> chain;
  while (!stack.empty()) {
    chain = stack.back();
    stack.pop_back();
    const Lane& last = net.lane(chain.back());
    if (static_cast<int>(chain.size()) > route_depth || last.successors.empty()) {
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
  return leaves;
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

// Constructor: per lanelet, the successor with the least turn.
void SafetyModule::Impl::find_straight_successors(const RoadNetwork& net) {
  straight_next.assign(net.size(), -1);
  for (const Lane& l : net.lanes())
    straight_next[static_cast<std::size_t>(l.index)] = straightest_successor(net, l.index);
}

SafetyModule::SafetyModule(const GridOcclusion& engine, const SafetyConfig& cfg, double dt_s,
                           std::size_t obstacle_slots)
    : eng_(engine), cfg_(cfg), dt_s_(dt_s), impl_(std::make_unique<Impl>()) {
  steps_ = checked_horizon_steps(cfg, dt_s);
  check_caps(cfg);
  impl_->tracks.assign(obstacle_slots, {});
  impl_->whole_fit = cfg.vehicle_fit == "whole";
  impl_->nearest_first = cfg.vehicle_order == "nearest";
  impl_->find_straight_successors(eng_.network());
  size_predictions();
  assessor_ = std::make_unique<RiskAssessor>(cfg, engine.config().threads);
}

// Constructor: capacity for every agent and prediction the caps allow.
void SafetyModule::size_predictions() {
  const std::size_t agents = static_cast<std::size_t>(max_agents());
  agents_.reserve(agents);
  const std::size_t preds = agents * static_cast<std::size_t>(cfg_.max_predictions_per_agent);
  const std::size_t ps = preds * static_cast<std::size_t>(steps_);
  for (auto* v :
       {&pred_.x, &pred_.y, &pred_.cos_h, &pred_.sin_h, &pred_.v, &pred_.var_xx, &pred_.var_xy, &pred_.var_yy})
    v->assign(ps, 0.0);
  pred_.mass_kg.assign(preds, 0.0);
  pred_.is_protected.assign(preds, 0);
  pred_.isotropic.assign(preds, 1);
  pred_.agent.assign(preds, -1);
  pred_.steps = steps_;
}

SafetyModule::~SafetyModule() = default;

int SafetyModule::max_agents() const { return cfg_.max_pedestrians + cfg_.max_vehicles + cfg_.max_tracked; }

void SafetyModule::set_reference(const CurvilinearFrame& gamma, const std::vector<int>& route_lanes) {
  // Steps, in order: 1. the reference path and the route's lanelets; 2. the
  // paths of the other lanelets that cross it (their lanelets are the
  // candidate lanes) and the walkable lanes; 3. each relevant cell's place
  // along the path, then 4. update()'s scratch, sized for the largest grid.
  const RoadNetwork& net = eng_.network();
  Impl& m = *impl_;
  m.set_route(net, gamma, route_lanes);
  m.find_crossing_paths(net, gamma, cfg_.route_depth, cfg_.phantoms_on_route);
  m.place_cells(eng_, gamma, cfg_.aoi_half_width_m);
}

// set_reference(), step 1: the reference path and which lanelets are on the route.
void SafetyModule::Impl::set_route(const RoadNetwork& net, const CurvilinearFrame& reference,
                                   const std::vector<int>& route_lanes) {
  gamma = reference;
  have_reference = reference.vertices().size() >= 2;
  on_route.assign(net.size(), 0);
  for (int l : route_lanes)
    if (l >= 0 && static_cast<std::size_t>(l) < net.size()) on_route[static_cast<std::size_t>(l)] = 1;
}

// set_reference(), step 2: the crossing paths of every lanelet off the route
// and, with route_lanes_too, the route lanes' own chains (lanes with some
// are the candidate lanes), and the walkable lanes.
void SafetyModule::Impl::find_crossing_paths(const RoadNetwork& net, const CurvilinearFrame& reference, int route_depth,
                                             bool route_lanes_too) {
  paths.clear();
  paths_begin.assign(net.size() + 1, 0);
  candidate_lanes.clear();
  walkable_lanes.clear();
  for (const Lane& l : net.lanes()) {
    paths_begin[static_cast<std::size_t>(l.index)] = paths.size();
    if (!have_reference || l.walkable) continue;
    if (!on_route[static_cast<std::size_t>(l.index)]) add_crossing_paths(net, reference, l.index, route_depth);
    else if (route_lanes_too) add_route_paths(net, reference, l.index, route_depth);
  }
  paths_begin[net.size()] = paths.size();
  for (const Lane& l : net.lanes())
    if (l.walkable && have_reference) walkable_lanes.push_back(l.index);
}

// set_reference(), step 2 for one lanelet: its distinct successor chains that
// cross the reference path, sorted by the distance to the crossing.
void SafetyModule::Impl::add_crossing_paths(const RoadNetwork& net, const CurvilinearFrame& reference, int lane,
                                            int route_depth) {
  const std::size_t first = paths.size();
  for (const std::vector<int>& leaf : successor_chains(net, lane, route_depth)) {
    Path p;
    if (!first_crossing(net, reference, leaf, p)) continue;
    for (int k = 0; k < p.n; ++k) p.lanes[static_cast<std::size_t>(k)] = leaf[static_cast<std::size_t>(k)];
    bool dup = false;
    for (std::size_t q = first; q < paths.size(); ++q) dup = dup || (paths[q].lanes == p.lanes && paths[q].n == p.n);
    if (dup) continue;
    if (!build_path_frame(net, p)) continue;
    paths.push_back(std::move(p));
  }
  std::sort(paths.begin() + static_cast<std::ptrdiff_t>(first), paths.end(),
            [](const Path& a, const Path& b) { return a.cross_s < b.cross_s; });
  if (paths.size() > first) candidate_lanes.push_back(lane);
}

// set_reference(), step 2 for a route lane: its successor chains as paths a
// phantom on it follows; it is on the reference path already (on_route).
void SafetyModule::Impl::add_route_paths(const RoadNetwork& net, const CurvilinearFrame& reference, int lane,
                                         int route_depth) {
  const std::size_t first = paths.size();
  const auto start = reference.project(net.lane(lane).frame.centre().front());
  for (const std::vector<int>& leaf : successor_chains(net, lane, route_depth)) {
    Path p;
    p.on_route = true;
    p.n = static_cast<int>(std::min<std::size_t>(leaf.size(), p.lanes.size()));
    for (int k = 0; k < p.n; ++k) {
      p.lanes[static_cast<std::size_t>(k)] = leaf[static_cast<std::size_t>(k)];
      p.cross_s += net.lane(leaf[static_cast<std::size_t>(k)]).length();
    }
    p.cross_gamma_s = start ? start->s : 0.0;
    if (!build_path_frame(net, p)) continue;
    paths.push_back(std::move(p));
  }
  if (paths.size() > first) candidate_lanes.push_back(lane);
}

// set_reference(), one chain: its first crossing with the reference path, a
// geometric crossing of the centre lines, or entering a lanelet of the route (a merge).
bool SafetyModule::Impl::first_crossing(const RoadNetwork& net, const CurvilinearFrame& reference,
                                        const std::vector<int>& chain, Path& out) const {
  const std::vector<Vec2>& gv = reference.vertices();
  const std::vector<double>& gs = reference.arc_lengths();
  double offset = 0;
  for (std::size_t k = 0; k < chain.size(); ++k) {
    const Lane& l = net.lane(chain[k]);
    if (k > 0 && on_route[static_cast<std::size_t>(chain[k])]) {
      const auto f = reference.project(l.frame.centre().front());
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
}

// set_reference(), one path: the centre line of its lanelets as its frame (false: degenerate).
bool SafetyModule::Impl::build_path_frame(const RoadNetwork& net, Path& p) {
  std::vector<Vec2> pts;
  for (int k = 0; k < p.n; ++k) {
    const auto& c = net.lane(p.lanes[static_cast<std::size_t>(k)]).frame.centre();
    pts.insert(pts.end(), c.begin() + (k > 0 && !pts.empty() ? 1 : 0), c.end());
  }
  try {
    p.frame = CurvilinearFrame(pts);
  } catch (const std::invalid_argument&) {
    return false;
  }
  return true;
}

// set_reference(), step 3: each relevant cell's place along the densified
// reference path, then the scratch sized for the largest lane grid.
void SafetyModule::Impl::place_cells(const GridOcclusion& eng, const CurvilinearFrame& reference, double half_width_m) {
  gpts = have_reference ? densify(reference.vertices(), kPathSampleM) : std::vector<Vec2>{};
  garc.assign(gpts.size(), 0.0);
  for (std::size_t i = 1; i < gpts.size(); ++i) garc[i] = garc[i - 1] + (gpts[i] - gpts[i - 1]).norm();
  build_path_chunks();
  for (auto* v : {&cell_gs, &cell_gd, &cell_lo, &cell_hi})
    v->assign(eng.cell_count(), std::numeric_limits<float>::quiet_NaN());
  std::size_t max_words = 1, max_table = 1;
  int max_rows = 1;
  for (int l : candidate_lanes) project_cells(eng, l, half_width_m, max_words, max_rows);
  for (int l : walkable_lanes) project_cells(eng, l, half_width_m, max_words, max_rows);
  for (int l : candidate_lanes) {
    const LaneGrid& g = eng.grids()[static_cast<std::size_t>(l)];
    max_table = std::max(max_table, static_cast<std::size_t>(g.rows + 1) * static_cast<std::size_t>(g.cols + 1));
  }
  size_scratch(max_rows, max_words, max_table);
}

// set_reference(), step 3 for one lane: its cells' nearest path points and
// path hulls; grows the largest grid seen so far.
void SafetyModule::Impl::project_cells(const GridOcclusion& eng, int lane, double half_width_m, std::size_t& max_words,
                                       int& max_rows) {
  const LaneGrid& g = eng.grids()[static_cast<std::size_t>(lane)];
  max_words = std::max(max_words, static_cast<std::size_t>(g.words));
  max_rows = std::max(max_rows, g.rows);
  const Vec2 o = eng.origin();
  for (std::size_t c = g.cell0; c < g.cell0 + g.cells(); ++c) {
    const Vec2 p(eng.cell_x()[c] + o.x(), eng.cell_y()[c] + o.y());
    double sn, dist, lo, hi;
    if (near_path(p, half_width_m, sn, dist, lo, hi)) {
      cell_gs[c] = static_cast<float>(sn);
      cell_gd[c] = static_cast<float>(dist);
      cell_lo[c] = static_cast<float>(lo);
      cell_hi[c] = static_cast<float>(hi);
    }
  }
}

// set_reference(), step 4: the per-lane masks and the candidate buffer, so that update() allocates nothing.
void SafetyModule::Impl::size_scratch(int max_rows, std::size_t max_words, std::size_t max_table) {
  rowmask.assign(static_cast<std::size_t>(max_rows) * max_words, 0);
  acc.assign(max_words, 0);
  row_area.assign(static_cast<std::size_t>(max_rows), 0.0);
  sat_area.assign(max_table, 0.0);
  sat_count.assign(max_table, 0);
  order.clear();
  order.reserve(static_cast<std::size_t>(max_rows));
  // Vehicles, walkable lanes, obstacles (at most one per slot) and the turn.
  const std::size_t cand =
      candidate_lanes.size() * kMaxVehicleCandidatesPerLane + walkable_lanes.size() + tracks.size() + 1;
  candidates.clear();
  candidates.reserve(cand);
}

void SafetyModule::update(int step, const EgoState& ego, std::span<const Observation> observations) {
  // Steps, in order:
  //   1. forget the last step's agents, predictions and candidates;
  //   2. obstacles out of sight: tracked agents and their predictions;
  //   only with a reference path:
  //   3. the area of interest along the path ahead of the ego;
  //   4. vehicle candidates at the front of the candidate lanes' occluded regions;
  //   5. pedestrian candidates on walkable lanelets and behind static obstacles;
  //   6. rank the candidates;
  //   7. the first ones within the caps become phantoms, with their predictions.
  clear_outputs();
  track_unseen_obstacles(step, observations);
  if (!impl_->have_reference) return;
  set_area_of_interest(ego);
  find_vehicle_candidates(observations);
  find_pedestrian_candidates(ego, observations);
  rank_candidates();
  place_phantoms();
}

// update(), step 1: no agents, predictions or candidates.
void SafetyModule::clear_outputs() {
  agents_.clear();
  pred_.count = 0;
  phantoms_ = tracked_ = 0;
  impl_->candidates.clear();
}

// update(), all agents: appends one prediction of agent `a` (its index), filled by pos(t, heading, v, var).
template <class Pos>
void SafetyModule::add_prediction(int a, Pos&& pos) {
  const int T = steps_;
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
  // Phantoms are predicted with their body scaled (the reference's shapes), and weigh what that shape weighs.
  const double sl = ag.phantom ? cfg_.prediction_length_scale : 1.0,
               sw = ag.phantom ? cfg_.prediction_width_scale : 1.0;
  pred_.mass_kg[jj] = mass_of(ag.type, sl * ag.length_m, sw * ag.width_m, cfg_);
  pred_.is_protected[jj] = protected_type(ag.type);
  pred_.isotropic[jj] = 1;
  pred_.agent[jj] = a;
  agents_[static_cast<std::size_t>(a)].predictions++;
}

// update(), step 2 with drop_tracks_in_view: whether a sensor now sees every
// place an obstacle last seen as `last`, unseen_s ago, could be (config.hpp).
bool SafetyModule::gone(const Observation& last, double unseen_s) const {
  return eng_.disc_in_view(last.position, track_reach_m(last, unseen_s, cfg_.track_reach_accel_mps2));
}

double track_reach_m(const Observation& last, double unseen_s, double accel_mps2) {
  return std::fabs(last.velocity_mps) * unseen_s + 0.5 * accel_mps2 * unseen_s * unseen_s +
         0.5 * std::hypot(last.length_m, last.width_m);
}

// update(), step 2: obstacles out of sight, kept for track_timeout_s from where they were last seen.
void SafetyModule::track_unseen_obstacles(int step, std::span<const Observation> observations) {
  Impl& m = *impl_;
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
    if (unseen > cfg_.track_timeout_s + 1e-9 || unseen < 0 || (cfg_.drop_tracks_in_view && gone(tr.last, unseen))) {
      tr.seen = false;
      continue;
    }
    if (static_cast<int>(agents_.size()) >= max_agents() || tracked_ >= cfg_.max_tracked) continue;
    const bool follows_lane = tr.last.type != AgentType::Pedestrian;
    if (follows_lane && !tr.lane_known) Impl::locate_lane(eng_.network(), tr);
    add_tracked_agent(static_cast<std::size_t>(ob.slot), unseen);
  }
}

// update(), step 2 for one obstacle, once per disappearance: the lanelet it
// drove on (holds it, heading within 90 deg, least |d|).
void SafetyModule::Impl::locate_lane(const RoadNetwork& net, Track& tr) {
  const Observation& last = tr.last;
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

// update(), step 2 for one obstacle: where it is t_s after it was last seen,
// along its lanelet (lane >= 0) or straight on, at its last speed. Always
// inlined, as when it was a lambda of update(): the compiler's contraction of
// velocity * t_s into advance()'s `s += dist` (-ffp-contract=fast, FMA) differs
// between the two call sites, and one shared out-of-line copy would change the
// last bit of tracked positions.
[[gnu::always_inline]] inline Vec2 SafetyModule::Impl::tracked_position(const RoadNetwork& net, const Track& tr,
                                                                        int lane, double t_s, double& heading) const {
  const Observation& last = tr.last;
  if (lane >= 0) return advance(net, lane, tr.s, tr.d, last.velocity_mps * t_s, heading);
  heading = last.orientation_rad;
  return last.position + last.velocity_mps * t_s * Vec2(std::cos(heading), std::sin(heading));
}

// update(), step 2 for one obstacle: the tracked agent in `slot`, unseen for
// `unseen` s, and its one prediction.
void SafetyModule::add_tracked_agent(std::size_t slot, double unseen) {
  const RoadNetwork& net = eng_.network();
  const Impl& m = *impl_;
  const Impl::Track& tr = m.tracks[slot];
  const Observation& last = tr.last;
  const bool follows_lane = last.type != AgentType::Pedestrian;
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
  double h0 = 0;
  a.position = m.tracked_position(net, tr, a.lane, unseen, h0);
  a.orientation_rad = h0;
  a.first_prediction = pred_.count;
  agents_.push_back(a);
  ++tracked_;
  add_prediction(static_cast<int>(agents_.size()) - 1, [&](int t, double& heading, double& v, double& var) {
    v = last.velocity_mps;
    var = prediction_variance(cfg_, k0 + t);
    return m.tracked_position(net, tr, a.lane, unseen + t * dt_s_, heading);
  });
}

// update(), step 3: the area of interest, from the ego along the reference path.
void SafetyModule::set_area_of_interest(const EgoState& ego) {
  Impl& m = *impl_;
  const auto fe = m.gamma.project(ego.position);
  const double s_ego = fe ? fe->s : 0.0;
  aoi_s0_ = s_ego;
  aoi_s1_ = s_ego + std::max(cfg_.aoi_time_s * std::max(0.0, ego.velocity_mps), cfg_.aoi_min_length_m);
  m.s_ego = s_ego;
  m.aoi_s0 = static_cast<float>(aoi_s0_);
  m.aoi_s1 = static_cast<float>(aoi_s1_);
  m.occ = eng_.occluded_bits();
  m.area = eng_.cell_area();
}

// update(), step 6: smallest rank key first (the time to the path; vehicles
// by distance under vehicle_order nearest); ties by type, place (deterministic).
void SafetyModule::rank_candidates() {
  std::sort(impl_->candidates.begin(), impl_->candidates.end(), [](const Impl::Candidate& a, const Impl::Candidate& b) {
    if (a.rank_key != b.rank_key) return a.rank_key < b.rank_key;
    if (a.type != b.type) return a.type < b.type;
    if (a.lane != b.lane) return a.lane < b.lane;
    if (a.row != b.row) return a.row < b.row;
    return a.col < b.col;
  });
}

// update(), step 7: the ranked candidates, within the caps per kind and in
// all, become phantoms with their predictions.
void SafetyModule::place_phantoms() {
  int peds = 0, vehicles = 0;
  for (const Impl::Candidate& c : impl_->candidates) {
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
    a.id = phantom_id(c.lane, c.row, c.col, c.type);
    a.first_prediction = pred_.count;
    if (ped) place_pedestrian_phantom(a, c.target);
    else place_vehicle_phantom(a, c.orientation_rad, c.s, c.d);
  }
}

// update(), step 7 for a pedestrian: walks straight to `target` on the path.
void SafetyModule::place_pedestrian_phantom(Agent a, const Vec2& target) {
  const Vec2 dir = (target - a.position).norm() > 1e-9 ? (target - a.position).normalized() : Vec2(1, 0);
  a.orientation_rad = std::atan2(dir.y(), dir.x());
  a.velocity_mps = cfg_.pedestrian_speed_mps;
  a.length_m = cfg_.pedestrian_length_m;
  a.width_m = cfg_.pedestrian_width_m;
  agents_.push_back(a);
  ++phantoms_;
  add_prediction(static_cast<int>(agents_.size()) - 1, [&](int t, double& heading, double& v, double& var) {
    heading = a.orientation_rad;
    v = a.velocity_mps;
    var = prediction_variance(cfg_, t);
    return Vec2(a.position + a.velocity_mps * t * dt_s_ * dir);
  });
}

// update(), step 7 for a vehicle at (s, d) of its lane: one prediction per
// crossing path ahead and end speed factor, within max_predictions_per_agent.
void SafetyModule::place_vehicle_phantom(Agent a, double orientation_rad, double s, double d) {
  const Impl& m = *impl_;
  const PhantomClass& cls = a.type == AgentType::Car       ? cfg_.car
                            : a.type == AgentType::Bicycle ? cfg_.bicycle
                                                           : cfg_.truck;
  a.orientation_rad = orientation_rad;
  a.velocity_mps = cls.speed_mps;
  a.length_m = cls.length_m;
  a.width_m = cls.width_m;
  agents_.push_back(a);
  ++phantoms_;
  const int ai = static_cast<int>(agents_.size()) - 1;
  const double v0 = cls.speed_mps, horizon = std::max(cfg_.horizon_s, 1e-9);
  for (std::size_t p = m.paths_begin[static_cast<std::size_t>(a.lane)];
       p < m.paths_begin[static_cast<std::size_t>(a.lane) + 1] &&
       agents_[static_cast<std::size_t>(ai)].predictions < cfg_.max_predictions_per_agent;
       ++p) {
    const Impl::Path& path = m.paths[p];
    if (path.cross_s < s) continue;  // already past this crossing
    for (double f : cfg_.end_speed_factors) {
      if (agents_[static_cast<std::size_t>(ai)].predictions >= cfg_.max_predictions_per_agent) break;
      const double acc = (f * v0 - v0) / horizon;
      add_prediction(ai, [&](int t, double& heading, double& v, double& var) {
        const double ts = t * dt_s_;
        v = std::max(0.0, v0 + acc * ts);
        const double sp = s + v0 * ts + 0.5 * acc * ts * ts;
        heading = path.frame.heading(sp);
        var = prediction_variance(cfg_, t);
        return path.frame.point(sp, d);
      });
    }
  }
}

// The first chunk of select_in_cost_order: most cycles pass within it, and
// it is still a batch worth the kernels.
constexpr int kRiskChunk = 32;

Selection SafetyModule::select_in_cost_order(const TrajectoryBatch& cost_sorted,
                                             std::span<TrajectoryRisk> risks) const {
  int done = 0;
  for (int chunk = kRiskChunk; done < cost_sorted.count; chunk *= 2) {
    const int n = std::min(chunk, cost_sorted.count - done);
    assessor_->assess_until_failure(cost_sorted, pred_, risks, done, n);
    const int pick = first_passing(risks, done, done + n, cfg_.r_max, cfg_.harm_max);
    if (pick >= 0) return Selection{pick, false};
    done += n;
  }
  // None passes: the fallback (by end speed), rated in full.
  const Selection s = select(cost_sorted, risks);
  if (s.index >= 0 && !risks[static_cast<std::size_t>(s.index)].complete) assess(cost_sorted, risks, s.index, 1);
  return s;
}

}  // namespace umbra
