#include "umbra/prediction.hpp"

#include <algorithm>
#include <cmath>

namespace umbra {
namespace {

// Successors considered per lanelet end (real junctions have at most a
// handful); the straightest come first.
constexpr int kMaxSuccessors = 8;
// A successor's direction is judged this far into it (m): its first
// vertices may still run along the junction's edge.
constexpr double kTurnProbeM = 10.0;

struct BranchSearch {
  const RoadNetwork& net;
  std::span<LaneBranch> out;
  int found = 0;
};

// The drivable successors of `lane`, by how little the heading turns.
int straightest_successors(const RoadNetwork& net, int lane, std::array<int, kMaxSuccessors>& order) {
  const Lane& l = net.lane(lane);
  const double h_end = l.frame.heading(l.length());
  std::array<std::pair<double, int>, kMaxSuccessors> by_turn{};
  int n = 0;
  for (int s : l.successors) {
    const Lane& ls = net.lane(s);
    if (ls.walkable || n == kMaxSuccessors) continue;
    by_turn[static_cast<std::size_t>(n++)] = {
        std::fabs(wrap_angle(ls.frame.heading(std::min(kTurnProbeM, ls.length())) - h_end)), s};
  }
  std::sort(by_turn.begin(), by_turn.begin() + n);
  for (int i = 0; i < n; ++i) order[static_cast<std::size_t>(i)] = by_turn[static_cast<std::size_t>(i)].second;
  return n;
}

// Depth first: a branch ends where it has covered `left_m`, at a lanelet
// without successors, or at kMaxBranchLanes lanes.
void extend(BranchSearch& bs, LaneBranch& cur, double left_m) {
  if (bs.found >= static_cast<int>(bs.out.size())) return;
  const int last = cur.lanes[static_cast<std::size_t>(cur.count - 1)];
  const double on_lane = bs.net.lane(last).length() - (cur.count == 1 ? cur.s0_m : 0.0);
  std::array<int, kMaxSuccessors> next{};
  const int n = left_m <= on_lane || cur.count == kMaxBranchLanes ? 0 : straightest_successors(bs.net, last, next);
  int taken = 0;
  for (int i = 0; i < n; ++i) {
    const int s = next[static_cast<std::size_t>(i)];
    if (std::find(cur.lanes.begin(), cur.lanes.begin() + cur.count, s) != cur.lanes.begin() + cur.count) continue;
    cur.lanes[static_cast<std::size_t>(cur.count++)] = s;
    extend(bs, cur, left_m - on_lane);
    --cur.count;
    ++taken;
  }
  if (taken == 0) bs.out[static_cast<std::size_t>(bs.found++)] = cur;
}

}  // namespace

int lane_branches(const RoadNetwork& net, const Vec2& p, double heading_rad, double distance_m,
                  const LanePredictionConfig& cfg, std::span<LaneBranch> out, RoadNetwork::LaneQuery& q) {
  const std::size_t room = std::min(out.size(), static_cast<std::size_t>(std::max(0, cfg.max_branches)));
  if (!cfg.follow_lanes || room == 0) return 0;
  int best = -1;
  double best_err = cfg.max_heading_error_rad;
  FrenetPoint at{};
  for (int l : net.lanes_at(p, q)) {
    const Lane& ln = net.lane(l);
    if (ln.walkable) continue;
    const auto fp = ln.frame.project(p);
    if (!fp) continue;
    const double err = std::fabs(wrap_angle(ln.frame.heading(fp->s) - heading_rad));
    if (err <= best_err) {
      best_err = err;
      best = l;
      at = *fp;
    }
  }
  if (best < 0) return 0;
  LaneBranch cur;
  cur.lanes[0] = best;
  cur.count = 1;
  cur.s0_m = at.s;
  cur.d_m = at.d;
  BranchSearch bs{net, out.first(room)};
  extend(bs, cur, distance_m);
  return bs.found;
}

void branch_pose(const RoadNetwork& net, const LaneBranch& b, double dist_m, Vec2& centre, double& heading_rad) {
  double s = b.s0_m + dist_m;
  for (int i = 0; i < b.count; ++i) {
    const LaneFrame& f = net.lane(b.lanes[static_cast<std::size_t>(i)]).frame;
    if (s <= f.length()) {
      centre = f.point(std::max(0.0, s), b.d_m);
      heading_rad = f.heading(std::max(0.0, s));
      return;
    }
    if (i + 1 == b.count) {  // past the branch's end: straight on
      heading_rad = f.heading(f.length());
      centre = f.point(f.length(), b.d_m) + (s - f.length()) * Vec2(std::cos(heading_rad), std::sin(heading_rad));
      return;
    }
    s -= f.length();
  }
}

void predict_along_branch(const RoadNetwork& net, const LaneBranch& b, double speed_mps, double dt_s, int steps,
                          const Vec2& offset, ObstacleForecast& f) {
  f.centre.resize(static_cast<std::size_t>(steps));
  f.heading_rad.resize(static_cast<std::size_t>(steps));
  for (int j = 0; j < steps; ++j) {
    const std::size_t jj = static_cast<std::size_t>(j);
    branch_pose(net, b, speed_mps * j * dt_s, f.centre[jj], f.heading_rad[jj]);
    f.centre[jj] += offset;
  }
}

}  // namespace umbra
