// The safety module's pedestrian phantom search (update(), step 5): behind
// visible static obstacles, behind the path's first turn, on walkable lanelets.
#include <algorithm>
#include <cmath>

#include "safety_impl.hpp"

namespace umbra {
namespace {
// A pedestrian behind an obstacle stands this far inside the shadow beyond
// half its width, so that a cell-sized error of the silhouette does not put it in view.
constexpr double kShadowInsetM = 0.1;
// The path is probed for turns every this many metres.
constexpr double kTurnSampleM = 0.5;
// Phantom ids of turn pedestrians: this column marks them (lanes' columns stay below 512).
constexpr int kTurnColumn = 0xFFFE;

// Whether some lanelet (walkable or not) holds p. O(lanelets); no allocation.
bool on_some_lanelet(const RoadNetwork& net, const Vec2& p) {
  for (const Lane& l : net.lanes())
    if (l.box.contains(p) && l.contains(p)) return true;
  return false;
}
}  // namespace

// update(), step 5: pedestrian candidates behind visible static obstacles
// near the ego (buildings with pedestrians_behind_buildings), behind the
// path's first turn, and on walkable lanelets (pedestrians_on_walkable).
void SafetyModule::find_pedestrian_candidates(const EgoState& ego, std::span<const Observation> observations) {
  if (!(cfg_.max_pedestrians > 0)) return;
  Impl& m = *impl_;
  m.win_s0 = m.aoi_s0;
  m.win_s1 = m.aoi_s1;
  if (cfg_.pedestrians_on_walkable)
    for (int li : m.walkable_lanes) add_walkable_candidate(li, observations);
  for (const Observation& ob : observations) {
    if (!ob.visible || !ob.is_static || (ob.position - ego.position).norm() > cfg_.pedestrian_obstacle_range_m)
      continue;
    if (ob.is_building && !cfg_.pedestrians_behind_buildings) continue;
    add_obstacle_candidate(ob, ego, observations);
  }
  if (cfg_.pedestrians_behind_turns) add_turn_candidate(observations);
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
      if (!m.in_window(cell)) continue;
      const double dc = (2.0 * (start + 0.5 * nw) / g.cols - 1.0) * lane.frame.half_width(sc);
      const Vec2 p = lane.frame.point(sc, dc);
      const Vec2 target = m.gamma.point(std::clamp(static_cast<double>(m.cell_gs[cell]), aoi_s0_, aoi_s1_), 0.0);
      const double t = (target - p).norm() / cfg_.pedestrian_speed_mps;
      if (!(t < best.time_to_path_s)) continue;
      if (safety_detail::touches_visible(observations, p, 0.0, pl, pl)) continue;
      best.time_to_path_s = best.rank_key = t;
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

// update(), step 5 for one static obstacle near the ego: just outside a
// silhouette corner, as seen from each sensor (the shadows are cast from the
// sensors, not the ego centre), the one nearest the path. Which obstacles are
// near stays measured from the ego position.
void SafetyModule::add_obstacle_candidate(const Observation& ob, const EgoState&,
                                          std::span<const Observation> observations) {
  Impl& m = *impl_;
  Impl::Candidate best{};
  best.time_to_path_s = 1e300;
  // One corner seen from `eye`; corner_id (2 * sensor + side) names it in the phantom's id.
  auto try_corner = [&](const Vec2& eye, const Vec2& corner, int corner_id) {
    // Past the corner along the sight line, then sideways into the shadow
    // (a silhouette ray only grazes the obstacle, so this stays outside it).
    const Vec2 radial = (corner - eye).normalized();
    Vec2 side(-radial.y(), radial.x());
    if (side.dot(ob.position - corner) < 0) side = -side;
    const Vec2 p = corner + cfg_.pedestrian_offset_m * radial + (0.5 * cfg_.pedestrian_width_m + kShadowInsetM) * side;
    if (eng_.point_visible(p)) return;
    double sn, dist, lo, hi;
    if (!m.near_path(p, cfg_.aoi_half_width_m, sn, dist, lo, hi) || hi < aoi_s0_ || lo > aoi_s1_) return;
    const Vec2 target = m.gamma.point(std::clamp(sn, aoi_s0_, aoi_s1_), 0.0);
    const double t = (target - p).norm() / cfg_.pedestrian_speed_mps;
    if (!(t < best.time_to_path_s)) return;
    if (safety_detail::touches_visible(observations, p, 0.0, cfg_.pedestrian_length_m, cfg_.pedestrian_width_m)) return;
    best.time_to_path_s = best.rank_key = t;
    best.type = AgentType::Pedestrian;
    best.lane = -1;
    best.row = ob.slot;
    best.col = corner_id;
    best.position = p;
    best.target = target;
  };
  const std::span<const SensorPose> sensors = eng_.sensor_poses();
  for (std::size_t k = 0; k < sensors.size(); ++k) {
    Vec2 lo_corner, hi_corner;
    safety_detail::silhouette_corners(ob, sensors[k].position, lo_corner, hi_corner);
    try_corner(sensors[k].position, lo_corner, 2 * static_cast<int>(k));
    try_corner(sensors[k].position, hi_corner, 2 * static_cast<int>(k) + 1);
  }
  if (best.time_to_path_s < 1e300) m.candidates.push_back(best);
}

// update(), step 5, behind turns: the first turn of the path within
// pedestrian_obstacle_range_m ahead (heading change over turn_window_m at
// least turn_min_angle_rad, at its apex); the pedestrian stands at the first
// occluded lanelet point on the inner side, probed outward from the path up to
// turn_probe_m, and walks to the apex. O(range / 0.5 m + probes * lanelets).
void SafetyModule::add_turn_candidate(std::span<const Observation> observations) {
  Impl& m = *impl_;
  const double half = 0.5 * cfg_.turn_window_m;
  const double s_end = std::min(aoi_s0_ + cfg_.pedestrian_obstacle_range_m, m.gamma.length() - half);
  double apex = -1, best = 0, side = 0;
  for (double s = std::max(aoi_s0_, half); s <= s_end; s += kTurnSampleM) {
    const double dh = wrap_angle(m.gamma.heading(s + half) - m.gamma.heading(s - half));
    if (std::fabs(dh) >= cfg_.turn_min_angle_rad && std::fabs(dh) > best) {
      best = std::fabs(dh);
      apex = s;
      side = dh > 0 ? 1.0 : -1.0;
    } else if (apex >= 0 && std::fabs(dh) < cfg_.turn_min_angle_rad) {
      break;  // past the first turn
    }
  }
  if (apex < 0) return;
  const Vec2 centre = m.gamma.point(apex, 0.0);
  const double h = m.gamma.heading(apex);
  const Vec2 inner = side * Vec2(-std::sin(h), std::cos(h));
  const double step = eng_.config().resolution_m;
  for (double r = step; r <= cfg_.turn_probe_m + 1e-9; r += step) {
    const Vec2 p = centre + r * inner;
    if (eng_.point_visible(p) || !on_some_lanelet(eng_.network(), p)) continue;
    if (safety_detail::touches_visible(observations, p, 0.0, cfg_.pedestrian_length_m, cfg_.pedestrian_width_m))
      continue;
    Impl::Candidate c{};
    c.type = AgentType::Pedestrian;
    c.lane = -1;
    c.row = static_cast<int>(std::lround(apex * 10.0));  // the apex in decimetres: same turn, same id
    c.col = kTurnColumn;
    c.position = p;
    c.target = centre;
    c.time_to_path_s = c.rank_key = r / cfg_.pedestrian_speed_mps;
    m.candidates.push_back(c);
    return;
  }
}

}  // namespace umbra
