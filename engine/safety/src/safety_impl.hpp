// The safety module's private parts, shared by its source files
// (safety.cpp: construction, tracked obstacles, predictions, ranking;
// phantom_vehicles.cpp and phantom_pedestrians.cpp: the phantom search).
// Not installed.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <span>
#include <vector>

#include "umbra/geometry.hpp"
#include "umbra/safety.hpp"

namespace umbra::safety_detail {

using u64 = std::uint64_t;

// Phantom placement: whether a footprint (centre c, heading h, l x w) overlaps a visible obstacle.
inline bool touches_visible(std::span<const Observation> observations, const Vec2& c, double h, double l, double w) {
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
inline std::array<VehicleKind, 3> vehicle_kinds(const SafetyConfig& cfg) {
  return {{{cfg.spawn_cars, AgentType::Car, &cfg.car, false},
           {cfg.spawn_bicycles, AgentType::Bicycle, &cfg.bicycle, true},
           {cfg.spawn_trucks, AgentType::Truck, &cfg.truck, false}}};
}

// Pedestrians behind an obstacle: the two corners of its box that bound its
// silhouette seen from `eye` (least and greatest angle from the line to its centre).
inline void silhouette_corners(const Observation& ob, const Vec2& eye, Vec2& lo_corner, Vec2& hi_corner) {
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
inline std::uint64_t phantom_id(int lane, int row, int col, AgentType type) {
  return (std::uint64_t{1} << 63) | (static_cast<std::uint64_t>(lane + 1) << 40) |
         (static_cast<std::uint64_t>(row & 0xFFFFF) << 20) | (static_cast<std::uint64_t>(col & 0xFFFF) << 4) |
         static_cast<std::uint64_t>(type);
}

}  // namespace umbra::safety_detail

namespace umbra {

struct SafetyModule::Impl {
  using u64 = safety_detail::u64;
  using VehicleKind = safety_detail::VehicleKind;
  // A successor chain from a lanelet that crosses the reference path.
  struct Path {
    std::array<int, 3> lanes{-1, -1, -1};
    int n = 0;
    bool on_route = false;     // a route lane's own chain: the phantom is on the path already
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
    double rank_key;  // smaller first: time to the path, or (vehicle_order nearest) squared distance along the path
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
  std::vector<u64> rowmask, acc;  // per-lane scratch: occluded cells in the window
  std::vector<double> row_area;
  // Per-lane scratch: summed-area tables of the window's occluded cells
  // ((rows + 1) x (cols + 1): area in m2 and count), and rows in search order.
  std::vector<double> sat_area;
  std::vector<int> sat_count;
  struct RowKey {
    double key;
    int row, col;
  };
  std::vector<RowKey> order;
  // This update's occluded cells and area of interest (in the cells'
  // precision), set by SafetyModule::set_area_of_interest for the phantom search.
  std::span<const u64> occ;
  std::span<const float> area;
  float aoi_s0 = 0, aoi_s1 = 0;
  float win_s0 = 0,
        win_s1 = 0;  // the window build_masks() and in_window() use: the area of interest or the vehicle search
  double s_ego = 0;
  // SafetyConfig's vehicle_fit and vehicle_order, read once at construction
  // (the phantom search tests them per spawn row).
  bool whole_fit = false, nearest_first = true;

  // Per kPathChunk consecutive gpts vertices, their bounding box (lo, hi):
  // near_path skips the chunks that hold neither p's nearest vertex nor one
  // within r.
  static constexpr std::size_t kPathChunk = 16;
  std::vector<std::array<Vec2, 2>> gchunk;
  void build_path_chunks() {
    gchunk.clear();
    for (std::size_t i = 0; i < gpts.size(); i += kPathChunk) {
      std::array<Vec2, 2> b{gpts[i], gpts[i]};
      for (std::size_t j = i; j < std::min(gpts.size(), i + kPathChunk); ++j) {
        b[0] = b[0].cwiseMin(gpts[j]);
        b[1] = b[1].cwiseMax(gpts[j]);
      }
      gchunk.push_back(b);
    }
  }
  // Squared distance from p to chunk k's box: no vertex of it is nearer.
  double chunk_dist2(std::size_t k, const Vec2& p) const {
    const Vec2 d = (gchunk[k][0] - p).cwiseMax(p - gchunk[k][1]).cwiseMax(Vec2::Zero());
    return d.squaredNorm();
  }

  // Nearest vertex of the densified reference path to p (arc length,
  // distance) and the arc-length hull of the vertices within r; false (and
  // the other outputs unset) when no vertex is within r. Any vertex's
  // distance bounds the nearest one's (the nearest box's vertices give it),
  // so the scan in vertex order (the first nearest vertex wins, as in a scan
  // of all) skips the chunks whose box is farther than that and than r:
  // O(vertices / kPathChunk + vertices near p). kChunkSlack keeps the skip
  // test below float rounding (contracted or not).
  bool near_path(const Vec2& p, double r, double& s_near, double& dist, double& lo, double& hi) const {
    constexpr double kChunkSlack = 1e-9;  // relative, on squared distances
    const double r2 = r * r;
    std::size_t nearest = 0;
    double nearest_d2 = 1e300;
    for (std::size_t k = 0; k < gchunk.size(); ++k)
      if (const double d2 = chunk_dist2(k, p); d2 < nearest_d2) nearest_d2 = d2, nearest = k;
    if (gchunk.empty() || nearest_d2 > r2 * (1 + kChunkSlack)) return false;
    double u = 1e300;  // from the nearest box's vertices: no less than the nearest vertex's
    for (std::size_t i = nearest * kPathChunk; i < std::min(gpts.size(), (nearest + 1) * kPathChunk); ++i)
      u = std::min(u, (gpts[i] - p).squaredNorm());
    const double bound = std::max(u, r2) * (1 + kChunkSlack);
    double best = 1e300;
    lo = 1e300;
    hi = -1e300;
    for (std::size_t k = 0; k < gchunk.size(); ++k) {
      if (chunk_dist2(k, p) > bound) continue;
      for (std::size_t i = k * kPathChunk; i < std::min(gpts.size(), (k + 1) * kPathChunk); ++i) {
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
  void find_crossing_paths(const RoadNetwork& net, const CurvilinearFrame& reference, int route_depth,
                           bool route_lanes_too);
  void add_crossing_paths(const RoadNetwork& net, const CurvilinearFrame& reference, int lane, int route_depth);
  bool first_crossing(const RoadNetwork& net, const CurvilinearFrame& reference, const std::vector<int>& chain,
                      Path& out) const;
  static bool build_path_frame(const RoadNetwork& net, Path& p);
  void place_cells(const GridOcclusion& eng, const CurvilinearFrame& reference, double half_width_m);
  void project_cells(const GridOcclusion& eng, int lane, double half_width_m, std::size_t& max_words, int& max_rows);
  void size_scratch(int max_rows, std::size_t max_words, std::size_t max_table);

  // update(), step 2: tracked obstacles.
  static void locate_lane(const RoadNetwork& net, Track& tr);
  Vec2 tracked_position(const RoadNetwork& net, const Track& tr, int lane, double t_s, double& heading) const;

  // update(), steps 4 and 5: the phantom search. in_aoi: within aoi_half_width_m
  // of the path between the area of interest's ends (false for NaN).
  bool in_aoi(std::size_t c) const { return cell_hi[c] >= aoi_s0 && cell_lo[c] <= aoi_s1; }
  bool in_window(std::size_t c) const { return cell_hi[c] >= win_s0 && cell_lo[c] <= win_s1; }
  double build_masks(const LaneGrid& g, bool with_tables = false);
  void build_tables(const LaneGrid& g);
  double table_sum(const LaneGrid& g, const std::vector<double>& t, int r0, int r1, int c0, int c1) const;
  int table_count(const LaneGrid& g, int r0, int r1, int c0, int c1) const;
  int skeleton_column(const LaneGrid& g, int r) const;
  void order_rows(const LaneGrid& g, int lo, int hi, bool nearest);
  bool place_at(const Lane& lane, const LaneGrid& g, const RowKey& rk, const VehicleKind& k, const SafetyConfig& cfg,
                std::span<const Observation> observations, Candidate& out) const;
  int whole_fit_column(const LaneGrid& g, int r0, int r1, int nw, bool right) const;
  void add_route_paths(const RoadNetwork& net, const CurvilinearFrame& reference, int lane, int route_depth);
  bool row_any(const LaneGrid& g, int r) const;
  void and_rows(const LaneGrid& g, int lo, int hi);
  double first_aoi_crossing(int lane, double s0, double s1) const;
  bool region_continues(const RoadNetwork& net, std::span<const LaneGrid> grids, int lane) const;
  double crossing_gap(int lane, double s, double length_m, double s0, double s1) const;
};

}  // namespace umbra
