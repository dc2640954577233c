// Routes from a planning problem's initial state to its goal, and the smooth
// reference path Γ through them.
#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

#include "umbra/error.hpp"
#include "umbra/geometry.hpp"
#include "umbra/road_network.hpp"
#include "umbra/route.hpp"

namespace umbra {
namespace {

// A lane change costs as much as driving this far, so routes prefer staying
// in lane.
constexpr double kLaneChangeCostM = 20.0;
// Length of the smooth transition of a lane change on the reference path.
constexpr double kLaneChangeLengthM = 20.0;
// Spacing of the reference path's vertices.
constexpr double kReferenceStepM = 0.5;
// A route without a goal position follows successors this far.
constexpr double kOpenRouteLengthM = 300.0;

bool drivable(const Lane& l) { return !l.walkable; }

// The lanes the initial state may start on, best first: the drivable lanes
// holding the point (else every lane holding it, else the nearest within
// 5 m), by heading agreement with the initial orientation (then index).
std::vector<int> start_lanes(const RoadNetwork& net, const State& s) {
  const Vec2 p = *s.position;
  std::vector<int> cand = net.lanes_at(p);
  std::vector<int> road;
  for (int c : cand)
    if (drivable(net.lane(c))) road.push_back(c);
  if (!road.empty()) cand = road;
  if (cand.empty()) {
    auto n = net.nearest_lane(p, 5.0);
    if (!n) return {};
    cand = {*n};
  }
  if (!s.orientation_rad) return cand;
  std::vector<std::pair<double, int>> by_err;
  for (int c : cand) {
    auto fp = net.lane(c).frame.project(p);
    const double err =
        fp ? std::abs(wrap_angle(net.lane(c).frame.heading(fp->s) - s.orientation_rad->mid())) : 4.0;  // > pi: last
    by_err.push_back({err, c});
  }
  std::stable_sort(by_err.begin(), by_err.end());
  cand.clear();
  for (const auto& e : by_err) cand.push_back(e.second);
  return cand;
}

// The goal's position and its shapes' centres; with `corners`, the shapes'
// corners too (a goal region may only touch a lanelet).
std::vector<Vec2> goal_points(const State& g, bool corners) {
  std::vector<Vec2> pts;
  if (g.position) pts.push_back(*g.position);
  for (const ShapePrimitive& p : g.position_shapes) {
    if (p.kind == ShapePrimitive::Kind::Polygon) {
      Vec2 m = Vec2::Zero();
      for (const Vec2& q : p.points) m += q;
      pts.push_back(m / static_cast<double>(p.points.size()));
    } else {
      pts.push_back(p.center);
    }
    if (corners && p.kind != ShapePrimitive::Kind::Circle)
      for (const Vec2& q : primitive_outline(p)) pts.push_back(q);
  }
  return pts;
}

}  // namespace

int straightest_successor(const RoadNetwork& net, int lane) {
  const Lane& l = net.lane(lane);
  int next = -1;
  double best = 1e9;
  const double h = l.frame.heading(l.length());
  for (int s : l.successors) {
    const double turn = std::fabs(wrap_angle(net.lane(s).frame.heading(0.0) - h));
    if (turn < best) {
      best = turn;
      next = s;
    }
  }
  return next;
}

std::vector<int> straightest_chain(const RoadNetwork& net, int start, double max_length_m) {
  std::vector<int> chain{start};
  std::vector<bool> seen(net.size(), false);
  seen[static_cast<std::size_t>(start)] = true;
  double length = net.lane(start).length();
  while (length < max_length_m) {
    const Lane& cur = net.lane(chain.back());
    int best = -1;
    double best_turn = std::numeric_limits<double>::infinity();
    for (int s : cur.successors) {
      const Lane& l = net.lane(s);
      if (seen[static_cast<std::size_t>(s)] || (drivable(cur) && !drivable(l))) continue;
      const double turn = std::abs(wrap_angle(l.frame.heading(l.length()) - l.frame.heading(0.0)));
      if (turn < best_turn) {
        best_turn = turn;
        best = s;
      }
    }
    if (best < 0) break;
    seen[static_cast<std::size_t>(best)] = true;
    chain.push_back(best);
    length += net.lane(best).length();
  }
  return chain;
}

CurvilinearFrame reference_path(const RoadNetwork& net, const std::vector<int>& lanes) {
  std::vector<Vec2> pts;
  double s_from = 0.0;  // where the current lane's part of the path starts
  for (std::size_t i = 0; i < lanes.size(); ++i) {
    const Lane& l = net.lane(lanes[i]);
    double s_to = l.length();
    double next_from = 0.0;
    if (i + 1 < lanes.size()) {
      const Lane& n = net.lane(lanes[i + 1]);
      const bool change = std::find(l.successors.begin(), l.successors.end(), n.index) == l.successors.end();
      if (change) {
        // Leave this lane before its middle and join the next after it; the
        // straight link between is smoothed below.
        const double mid = 0.5 * l.length();
        s_to = std::max(s_from, mid - 0.5 * kLaneChangeLengthM);
        auto fp = n.frame.project(l.frame.point(std::min(l.length(), mid + 0.5 * kLaneChangeLengthM)));
        next_from = fp ? std::clamp(fp->s, 0.0, n.length()) : 0.0;
      }
    }
    const auto& v = l.frame.centre();
    const auto& s = l.frame.arc_lengths();
    pts.push_back(l.frame.point(s_from));
    for (std::size_t k = 0; k < v.size(); ++k)
      if (s[k] > s_from && s[k] < s_to) pts.push_back(v[k]);
    pts.push_back(l.frame.point(s_to));
    s_from = next_from;
  }
  std::vector<Vec2> dense = densify(pts, kReferenceStepM);
  // Chaikin-like smoothing with fixed ends removes the kinks at lane joints
  // and lane changes (a few centimetres on smooth lanes).
  for (int iter = 0; iter < 3 && dense.size() > 2; ++iter) {
    std::vector<Vec2> sm = dense;
    for (std::size_t k = 1; k + 1 < dense.size(); ++k)
      sm[k] = 0.25 * dense[k - 1] + 0.5 * dense[k] + 0.25 * dense[k + 1];
    dense.swap(sm);
  }
  return CurvilinearFrame(dense);
}

namespace {

// Dijkstra over successors (cost: lane length) and same-direction
// neighbours (cost: a lane change) from `start` to the first goal lane;
// ties broken by index for determinism. Empty when none is reachable.
std::vector<int> shortest_route(const RoadNetwork& net, int start, const std::vector<bool>& goal) {
  const std::size_t n = net.size();
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  std::vector<int> prev(n, -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> q;
  dist[static_cast<std::size_t>(start)] = 0;
  q.push({0.0, start});
  int reached = -1;
  while (!q.empty()) {
    // Plain variables, not a structured binding: clang 14 (the fuzz build)
    // cannot capture bindings in the lambda below.
    const double d = q.top().first;
    const int u = q.top().second;
    q.pop();
    if (d > dist[static_cast<std::size_t>(u)]) continue;
    if (goal[static_cast<std::size_t>(u)]) {
      reached = u;
      break;
    }
    const Lane& l = net.lane(u);
    auto relax = [&](int v, double w) {
      if (v < 0 || !drivable(net.lane(v))) return;
      if (d + w < dist[static_cast<std::size_t>(v)]) {
        dist[static_cast<std::size_t>(v)] = d + w;
        prev[static_cast<std::size_t>(v)] = u;
        q.push({d + w, v});
      }
    };
    for (int s : l.successors) relax(s, l.length());
    if (l.left_same_direction) relax(l.left, kLaneChangeCostM);
    if (l.right_same_direction) relax(l.right, kLaneChangeCostM);
  }
  std::vector<int> lanes;
  for (int v = reached; v >= 0; v = prev[static_cast<std::size_t>(v)]) lanes.push_back(v);
  std::reverse(lanes.begin(), lanes.end());
  return lanes;
}

// The goal lanes: those the goal states name and the drivable ones holding
// their positions or shapes' centres (with `corners`, any corner too).
std::vector<bool> goal_lanes(const RoadNetwork& net, const PlanningProblem& pp, bool corners, bool& any_goal) {
  std::vector<bool> goal(net.size(), false);
  any_goal = false;
  for (const State& g : pp.goal_states) {
    for (Id id : g.position_lanelets)
      if (auto i = net.index_of(id)) goal[static_cast<std::size_t>(*i)] = any_goal = true;
    for (const Vec2& p : goal_points(g, corners))
      for (int i : net.lanes_at(p))
        if (drivable(net.lane(i))) goal[static_cast<std::size_t>(i)] = any_goal = true;
  }
  return goal;
}

}  // namespace

Route plan_route(const RoadNetwork& net, const PlanningProblem& pp, const std::string& file) {
  if (!pp.initial_state.position)
    throw InputError(file, pp.line, "planning problem " + std::to_string(pp.id) + " has no initial position");
  const std::vector<int> starts = start_lanes(net, pp.initial_state);
  if (starts.empty())
    throw InputError(file, pp.initial_state.line,
                     "initial state of planning problem " + std::to_string(pp.id) + " lies on no lanelet");
  // The lanes holding the goal's centre first, so the route runs into the
  // region; those it only touches with a corner when no route reaches those.
  bool any_goal = false;
  Route r;
  for (bool corners : {false, true}) {
    bool any = false;
    const std::vector<bool> goal = goal_lanes(net, pp, corners, any);
    any_goal = any_goal || any;
    for (std::size_t i = 0; any && i < starts.size() && r.lanes.empty(); ++i)
      r.lanes = shortest_route(net, starts[i], goal);
    if (!r.lanes.empty()) break;
  }
  r.reaches_goal = !r.lanes.empty();
  if (!r.reaches_goal) {
    if (any_goal)
      r.warning = file + ":" + std::to_string(pp.line) + ": no route from the initial state of planning problem " +
                  std::to_string(pp.id) + " to its goal: driving the straightest chain";
    r.lanes = straightest_chain(net, starts.front(), kOpenRouteLengthM);
  }
  r.reference = reference_path(net, r.lanes);
  return r;
}

}  // namespace umbra
