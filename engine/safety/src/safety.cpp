#include "umbra/safety.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "umbra/geometry.hpp"
#include "umbra/kernels/risk.hpp"
#include "umbra/route.hpp"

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

bool protected_type(AgentType t) { return t == AgentType::Car || t == AgentType::Truck || t == AgentType::Bus; }

// Predictions: the position variance after k steps.
double prediction_variance(const SafetyConfig& cfg, double k) {
  return cfg.variance0_m2 * std::pow(cfg.variance_growth_per_step, k);
}

// Phantom placement: whether a footprint (centre c, heading h, l x w) overlaps a visible obstacle.
bool touches_visible(std::span<const Observation> observations, const Vec2& c, double h, double l, double w) {
  for (const Observation& ob : observations)
    if (ob.visible && boxes_overlap(c, h, l, w, ob.position, ob.orientation_rad, ob.length_m, ob.width_m)) return true;
  return false;
}

// A vehicle phantom class as the search for vehicle candidates uses it.
struct VehicleKind {
  bool on;
  AgentType type;
  const PhantomClass* cls;
  bool right;  // fit in the rightmost columns (else nearest the centre)
};

// Vehicle candidates: the classes tried in each occluded region, in this order.
std::array<VehicleKind, 3> vehicle_kinds(const SafetyConfig& cfg) {
  return {{{cfg.spawn_cars, AgentType::Car, &cfg.car, false},
           {cfg.spawn_bicycles, AgentType::Bicycle, &cfg.bicycle, true},
           {cfg.spawn_trucks, AgentType::Truck, &cfg.truck, false}}};
}

// Pedestrians behind an obstacle: the two corners of its box that bound its
// silhouette seen from `eye` (least and greatest angle from the line to its centre).
void silhouette_corners(const Observation& ob, const Vec2& eye, Vec2& lo_corner, Vec2& hi_corner) {
  const Vec2 u(std::cos(ob.orientation_rad), std::sin(ob.orientation_rad)), v(-u.y(), u.x());
  const Vec2 to_c = (ob.position - eye).normalized();
  lo_corner = ob.position;
  hi_corner = ob.position;
  double lo_a = 1e9, hi_a = -1e9;
  for (int k = 0; k < 4; ++k) {
    const Vec2 corner = ob.position + (k & 1 ? 0.5 : -0.5) * ob.length_m * u + (k & 2 ? 0.5 : -0.5) * ob.width_m * v;
    const Vec2 rel = corner - eye;
    const double ang = std::atan2(to_c.x() * rel.y() - to_c.y() * rel.x(), to_c.dot(rel));
    if (ang < lo_a) {
      lo_a = ang;
      lo_corner = corner;
    }
    if (ang > hi_a) {
      hi_a = ang;
      hi_corner = corner;
    }
  }
}

// Phantoms: same place, same id: lane (or obstacle slot) | row | column | type.
std::uint64_t phantom_id(int lane, int row, int col, AgentType type) {
  return (std::uint64_t{1} << 63) | (static_cast<std::uint64_t>(lane + 1) << 40) |
         (static_cast<std::uint64_t>(row & 0xFFFFF) << 20) | (static_cast<std::uint64_t>(col & 0xFFFF) << 4) |
         static_cast<std::uint64_t>(type);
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
    double s, d;  // in the lanelet (vehicles)
    Vec2 target;  // pedestrians: the point of the path they walk to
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
  std::vector<Vec2> gpts;          // the reference path, densified
  std::vector<double> garc;        // arc length of each gpts vertex
  std::vector<int> straight_next;  // per lane: the successor with the least turn (-1: none)
  std::vector<Track> tracks;
  std::vector<Candidate> candidates;
  std::vector<u64> rowmask, acc;  // per-lane scratch: occluded cells in the area of interest
  std::vector<double> row_area;
  // This update's occluded cells and area of interest (in the cells'
  // precision), set by SafetyModule::set_area_of_interest for the phantom search.
  std::span<const u64> occ;
  std::span<const float> area;
  float aoi_s0 = 0, aoi_s1 = 0;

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
      return l.frame.point(std::max(0.0, s),
                           std::clamp(d, -l.frame.half_width(std::max(0.0, s)), l.frame.half_width(std::max(0.0, s))));
    }
    heading = l.frame.heading(len);
    return l.frame.point(len, 0.0) + (s - len) * l.frame.tangent(len);
  }

  // The constructor's and set_reference()'s steps.
  void find_straight_successors(const RoadNetwork& net);
  void set_route(const RoadNetwork& net, const CurvilinearFrame& reference, const std::vector<int>& route_lanes);
  void find_crossing_paths(const RoadNetwork& net, const CurvilinearFrame& reference, int route_depth);
  void add_crossing_paths(const RoadNetwork& net, const CurvilinearFrame& reference, int lane, int route_depth);
  bool first_crossing(const RoadNetwork& net, const CurvilinearFrame& reference, const std::vector<int>& chain,
                      Path& out) const;
  static bool build_path_frame(const RoadNetwork& net, Path& p);
  void place_cells(const GridOcclusion& eng, const CurvilinearFrame& reference, double half_width_m);
  void project_cells(const GridOcclusion& eng, int lane, double half_width_m, std::size_t& max_words, int& max_rows);
  void size_scratch(int max_rows, std::size_t max_words);

  // update(), step 2: tracked obstacles.
  static void locate_lane(const RoadNetwork& net, Track& tr);
  Vec2 tracked_position(const RoadNetwork& net, const Track& tr, int lane, double t_s, double& heading) const;

  // update(), steps 4 and 5: the phantom search. in_aoi: within aoi_half_width_m
  // of the path between the area of interest's ends (false for NaN).
  bool in_aoi(std::size_t c) const { return cell_hi[c] >= aoi_s0 && cell_lo[c] <= aoi_s1; }
  double build_masks(const LaneGrid& g);
  bool row_any(const LaneGrid& g, int r) const;
  void and_rows(const LaneGrid& g, int lo, int hi);
  double first_aoi_crossing(int lane, double s0, double s1) const;
  bool region_continues(const RoadNetwork& net, std::span<const LaneGrid> grids, int lane) const;
  bool fit(const Lane& lane, const LaneGrid& g, int lo, int hi, const VehicleKind& k,
           std::span<const Observation> observations, Candidate& out);
  int fit_column(const LaneGrid& g, int nw, bool right) const;
  double crossing_gap(int lane, double s, double length_m, double s0, double s1) const;
};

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
  m.find_crossing_paths(net, gamma, cfg_.route_depth);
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
// (those with some are the candidate lanes), and the walkable lanes.
void SafetyModule::Impl::find_crossing_paths(const RoadNetwork& net, const CurvilinearFrame& reference,
                                             int route_depth) {
  paths.clear();
  paths_begin.assign(net.size() + 1, 0);
  candidate_lanes.clear();
  walkable_lanes.clear();
  for (const Lane& l : net.lanes()) {
    paths_begin[static_cast<std::size_t>(l.index)] = paths.size();
    if (!have_reference || l.walkable || on_route[static_cast<std::size_t>(l.index)]) continue;
    add_crossing_paths(net, reference, l.index, route_depth);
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
  for (auto* v : {&cell_gs, &cell_gd, &cell_lo, &cell_hi})
    v->assign(eng.cell_count(), std::numeric_limits<float>::quiet_NaN());
  std::size_t max_words = 1;
  int max_rows = 1;
  for (int l : candidate_lanes) project_cells(eng, l, half_width_m, max_words, max_rows);
  for (int l : walkable_lanes) project_cells(eng, l, half_width_m, max_words, max_rows);
  size_scratch(max_rows, max_words);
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
void SafetyModule::Impl::size_scratch(int max_rows, std::size_t max_words) {
  rowmask.assign(static_cast<std::size_t>(max_rows) * max_words, 0);
  acc.assign(max_words, 0);
  row_area.assign(static_cast<std::size_t>(max_rows), 0.0);
  const std::size_t cand = candidate_lanes.size() * kMaxRegionsPerLane * 3 + walkable_lanes.size() + tracks.size() + 1;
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
  pred_.mass_kg[jj] = mass_of(ag.type, ag.length_m, ag.width_m, cfg_);
  pred_.is_protected[jj] = protected_type(ag.type);
  pred_.isotropic[jj] = 1;
  pred_.agent[jj] = a;
  agents_[static_cast<std::size_t>(a)].predictions++;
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
    if (unseen > cfg_.track_timeout_s + 1e-9 || unseen < 0) {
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
  m.aoi_s0 = static_cast<float>(aoi_s0_);
  m.aoi_s1 = static_cast<float>(aoi_s1_);
  m.occ = eng_.occluded_bits();
  m.area = eng_.cell_area();
}

// update(), steps 4 and 5: the row masks of lane g, its occluded cells in the
// area of interest; returns their total area.
double SafetyModule::Impl::build_masks(const LaneGrid& g) {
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
      rowmask[static_cast<std::size_t>(r) * g.words + w] = keep;
    }
    row_area[static_cast<std::size_t>(r)] = ra;
    total += ra;
  }
  return total;
}

// update(), steps 4 and 5: whether row r of the masks has a cell.
bool SafetyModule::Impl::row_any(const LaneGrid& g, int r) const {
  for (int w = 0; w < g.words; ++w)
    if (rowmask[static_cast<std::size_t>(r) * g.words + w]) return true;
  return false;
}

// update(), steps 4 and 5: acc = AND of the row masks of rows [lo, hi]: cells
// occluded along a footprint's whole length.
void SafetyModule::Impl::and_rows(const LaneGrid& g, int lo, int hi) {
  for (int w = 0; w < g.words; ++w) {
    u64 a = ~u64{0};
    for (int q = lo; q <= hi; ++q) a &= rowmask[static_cast<std::size_t>(q) * g.words + w];
    acc[static_cast<std::size_t>(w)] = a;
  }
}

// update(), step 4: vehicle candidates in the occluded regions of each
// candidate lane, from its downstream end.
void SafetyModule::find_vehicle_candidates(std::span<const Observation> observations) {
  if (!(cfg_.max_vehicles > 0)) return;
  const RoadNetwork& net = eng_.network();
  Impl& m = *impl_;
  const std::span<const LaneGrid> grids = eng_.grids();
  for (int li : m.candidate_lanes) {
    const LaneGrid& g = grids[static_cast<std::size_t>(li)];
    // Paths from here whose crossing lies in the area of interest.
    if (m.first_aoi_crossing(li, aoi_s0_, aoi_s1_) < 0) continue;
    if (m.build_masks(g) < cfg_.min_occluded_area_m2) continue;
    int r = g.rows - 1, regions = 0;
    while (r >= 0 && regions < kMaxRegionsPerLane) {
      while (r >= 0 && !m.row_any(g, r)) --r;
      if (r < 0) break;
      const int hi = r;
      double reg_area = 0;
      while (r >= 0 && m.row_any(g, r)) reg_area += m.row_area[static_cast<std::size_t>(r--)];
      const int lo = r + 1;
      ++regions;
      if (reg_area < cfg_.min_occluded_area_m2) continue;
      // A region running into a successor that is itself a candidate with
      // occluded cells at its start belongs to that successor's front.
      if (hi == g.rows - 1 && m.region_continues(net, grids, li)) continue;
      add_region_candidates(li, lo, hi, reg_area, observations);
    }
  }
}

// update(), step 4 for one lane: cross_s of its first path whose crossing
// lies in the area of interest [s0, s1] (-1: none).
double SafetyModule::Impl::first_aoi_crossing(int lane, double s0, double s1) const {
  for (std::size_t p = paths_begin[static_cast<std::size_t>(lane)]; p < paths_begin[static_cast<std::size_t>(lane) + 1];
       ++p)
    if (paths[p].cross_gamma_s >= s0 && paths[p].cross_gamma_s <= s1) return paths[p].cross_s;
  return -1;
}

// update(), step 4 for a region at the end of a lane: whether a successor that
// is a candidate lane has occluded cells in the area of interest.
bool SafetyModule::Impl::region_continues(const RoadNetwork& net, std::span<const LaneGrid> grids, int lane) const {
  bool continues = false;
  for (int sx : net.lane(lane).successors) {
    if (!std::binary_search(candidate_lanes.begin(), candidate_lanes.end(), sx)) continue;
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
  return continues;
}

// update(), step 4 for one region (rows [lo, hi] of lane li): a candidate of
// each enabled vehicle class that fits in it with a crossing ahead.
void SafetyModule::add_region_candidates(int li, int lo, int hi, double reg_area,
                                         std::span<const Observation> observations) {
  Impl& m = *impl_;
  const LaneGrid& g = eng_.grids()[static_cast<std::size_t>(li)];
  const Lane& lane = eng_.network().lane(g.lane);
  for (const VehicleKind& k : vehicle_kinds(cfg_)) {
    if (!k.on || reg_area < k.cls->min_area_m2) continue;
    Impl::Candidate c{};
    c.type = k.type;
    if (!m.fit(lane, g, lo, hi, k, observations, c)) continue;
    // Time to the nearest crossing ahead of the phantom's front.
    const double best = m.crossing_gap(li, c.s, k.cls->length_m, aoi_s0_, aoi_s1_);
    if (best < 0) continue;
    c.time_to_path_s = best / k.cls->speed_mps;
    m.candidates.push_back(c);
  }
}

// update(), step 4: the front fit of class k's fit_length x fit_width rectangle
// in rows [lo, hi] of lane g (scanning upstream from hi) clear of visible obstacles.
bool SafetyModule::Impl::fit(const Lane& lane, const LaneGrid& g, int lo, int hi, const VehicleKind& k,
                             std::span<const Observation> observations, Candidate& out) {
  const double fl = k.cls->fit_length_m, fw = k.cls->fit_width_m;
  const int nl = std::max(1, static_cast<int>(std::ceil(fl / g.ds_m - 1e-9)));
  for (int r = hi; r - nl + 1 >= lo; --r) {
    and_rows(g, r - nl + 1, r);
    const double sc = (r + 1 - 0.5 * nl) * g.ds_m;
    const double col_w = 2.0 * lane.frame.half_width(sc) / g.cols;
    const int nw = std::max(1, static_cast<int>(std::ceil(fw / col_w - 1e-9)));
    if (nw > g.cols) return false;
    const int best_c = fit_column(g, nw, k.right);
    if (best_c < 0) continue;
    const double dc = (2.0 * (best_c + 0.5 * nw) / g.cols - 1.0) * lane.frame.half_width(sc);
    const Vec2 p = lane.frame.point(sc, dc);
    const double h = lane.frame.heading(sc);
    if (touches_visible(observations, p, h, fl, fw)) continue;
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
}

// update(), step 4: the first column of a run of nw occluded columns in acc,
// the rightmost run when `right`, else the one nearest the centre (-1: none).
int SafetyModule::Impl::fit_column(const LaneGrid& g, int nw, bool right) const {
  int run = 0, best_c = -1;
  double best_off = 1e9;
  for (int c = 0; c < g.cols; ++c) {
    run = (acc[static_cast<std::size_t>(c / 64)] >> (c % 64) & 1u) ? run + 1 : 0;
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
  return best_c;
}

// update(), step 4 for one candidate: the distance from its front (centre at
// s, length_m long) to the nearest crossing ahead in the area of interest (-1: none).
double SafetyModule::Impl::crossing_gap(int lane, double s, double length_m, double s0, double s1) const {
  double best = -1;
  for (std::size_t p = paths_begin[static_cast<std::size_t>(lane)]; p < paths_begin[static_cast<std::size_t>(lane) + 1];
       ++p) {
    const auto& path = paths[p];
    if (path.cross_gamma_s < s0 || path.cross_gamma_s > s1) continue;
    const double gap = path.cross_s - (s + 0.5 * length_m);
    if (gap > -0.5 * length_m && (best < 0 || gap < best)) best = std::max(0.0, gap);
  }
  return best;
}

// update(), step 5: pedestrian candidates, on walkable lanelets and behind visible static obstacles near the ego.
void SafetyModule::find_pedestrian_candidates(const EgoState& ego, std::span<const Observation> observations) {
  if (!(cfg_.max_pedestrians > 0)) return;
  for (int li : impl_->walkable_lanes) add_walkable_candidate(li, observations);
  for (const Observation& ob : observations) {
    if (!ob.visible || !ob.is_static || (ob.position - ego.position).norm() > cfg_.pedestrian_obstacle_range_m)
      continue;
    add_obstacle_candidate(ob, ego, observations);
  }
}

// update(), step 5 for one walkable lanelet: the fitting occluded cell nearest the path.
void SafetyModule::add_walkable_candidate(int li, std::span<const Observation> observations) {
  Impl& m = *impl_;
  const double pl = std::max(cfg_.pedestrian_length_m, cfg_.pedestrian_width_m);
  const LaneGrid& g = eng_.grids()[static_cast<std::size_t>(li)];
  if (m.build_masks(g) < cfg_.min_occluded_area_m2) return;
  const Lane& lane = eng_.network().lane(li);
  const int nl = std::max(1, static_cast<int>(std::ceil(pl / g.ds_m - 1e-9)));
  Impl::Candidate best{};
  best.time_to_path_s = 1e300;
  for (int r = nl - 1; r < g.rows; ++r) {
    m.and_rows(g, r - nl + 1, r);
    const double sc = (r + 1 - 0.5 * nl) * g.ds_m;
    const double col_w = 2.0 * lane.frame.half_width(sc) / g.cols;
    const int nw = std::max(1, static_cast<int>(std::ceil(pl / col_w - 1e-9)));
    int run = 0;
    for (int c = 0; c < g.cols; ++c) {
      run = (m.acc[static_cast<std::size_t>(c / 64)] >> (c % 64) & 1u) ? run + 1 : 0;
      if (run < nw) continue;
      const int start = c - nw + 1;
      const int mid_r = r - nl / 2, mid_c = start + nw / 2;
      const std::size_t cell = g.cell0 + static_cast<std::size_t>(mid_r) * g.cols + static_cast<std::size_t>(mid_c);
      if (!m.in_aoi(cell)) continue;
      const double dc = (2.0 * (start + 0.5 * nw) / g.cols - 1.0) * lane.frame.half_width(sc);
      const Vec2 p = lane.frame.point(sc, dc);
      const Vec2 target = m.gamma.point(std::clamp(static_cast<double>(m.cell_gs[cell]), aoi_s0_, aoi_s1_), 0.0);
      const double t = (target - p).norm() / cfg_.pedestrian_speed_mps;
      if (!(t < best.time_to_path_s)) continue;
      if (touches_visible(observations, p, 0.0, pl, pl)) continue;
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

// update(), step 5 for one static obstacle near the ego: just outside the
// silhouette corner nearer the path.
void SafetyModule::add_obstacle_candidate(const Observation& ob, const EgoState& ego,
                                          std::span<const Observation> observations) {
  Impl& m = *impl_;
  Vec2 lo_corner, hi_corner;
  silhouette_corners(ob, ego.position, lo_corner, hi_corner);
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
    const Vec2 p = corner + cfg_.pedestrian_offset_m * radial + (0.5 * cfg_.pedestrian_width_m + kShadowInsetM) * side;
    if (eng_.point_visible(p)) continue;
    double sn, dist, lo, hi;
    if (!m.near_path(p, cfg_.aoi_half_width_m, sn, dist, lo, hi) || hi < aoi_s0_ || lo > aoi_s1_) continue;
    const Vec2 target = m.gamma.point(std::clamp(sn, aoi_s0_, aoi_s1_), 0.0);
    const double t = (target - p).norm() / cfg_.pedestrian_speed_mps;
    if (!(t < best.time_to_path_s)) continue;
    if (touches_visible(observations, p, 0.0, cfg_.pedestrian_length_m, cfg_.pedestrian_width_m)) continue;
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

// update(), step 6: soonest at the path first; ties by type, place (deterministic).
void SafetyModule::rank_candidates() {
  std::sort(impl_->candidates.begin(), impl_->candidates.end(), [](const Impl::Candidate& a, const Impl::Candidate& b) {
    if (a.time_to_path_s != b.time_to_path_s) return a.time_to_path_s < b.time_to_path_s;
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

}  // namespace umbra
