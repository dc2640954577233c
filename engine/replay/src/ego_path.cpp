#include "umbra/ego_path.hpp"

#include <algorithm>
#include <cmath>

#include "umbra/error.hpp"
#include "umbra/route.hpp"

namespace umbra {
namespace {
// The ego drives at least this fast along the route, so a run with a
// standing initial state still moves.
constexpr double kMinRouteSpeedMps = 1.0;
// A scenario without a duration (a map: nothing moves, no goal time) is
// driven to the route's end, at most this many steps (1,000 s at 0.1 s).
constexpr int kMaxRouteSteps = 10'000;
}  // namespace

EgoPath ego_along_route(const Scenario& sc, const RoadNetwork& net) {
  if (sc.planning_problems.empty())
    throw InputError(sc.file, 0, "no planning problem to take the ego from; give --ego FILE.csv");
  const PlanningProblem& pp = sc.planning_problems.front();
  Route r = plan_route(net, pp, sc.file);
  auto start = r.reference.project(*pp.initial_state.position);
  if (!start) throw InputError(sc.file, pp.initial_state.line, "initial state is off the route");
  const double v =
      std::max(kMinRouteSpeedMps, pp.initial_state.velocity_mps ? pp.initial_state.velocity_mps->mid() : 0.0);
  const int t0 = pp.initial_state.time_step ? static_cast<int>(pp.initial_state.time_step->lo) : 0;
  const int n = sc.last_step() > t0 ? sc.last_step() - t0 + 1 : kMaxRouteSteps;
  EgoPath e;
  e.route = r.reference.vertices();
  for (int k = 0; k < n; ++k) {
    const double s = start->s + v * sc.dt_s * k;
    if (s > r.reference.length()) break;
    e.steps.push_back(t0 + k);
    e.states.push_back({r.reference.point(s), r.reference.heading(s), v});
  }
  return e;
}

void ego_path_batch(const EgoPath& ego, int k, int steps, TrajectoryBatch& batch) {
  if (batch.count != 1 || batch.steps != steps) batch.resize(1, steps);
  const int n = static_cast<int>(ego.states.size());
  for (int t = 0; t < steps; ++t) {
    const EgoState& e = ego.states[static_cast<std::size_t>(std::clamp(k + t, 0, n - 1))];
    const std::size_t i = static_cast<std::size_t>(t);
    batch.x[i] = e.position.x();
    batch.y[i] = e.position.y();
    batch.orientation_rad[i] = e.orientation_rad;
    batch.velocity_mps[i] = e.velocity_mps;
  }
}

ReferencePath ego_reference(const Scenario& sc, const RoadNetwork& net, const EgoPath& ego, bool from_route) {
  ReferencePath r;
  if (from_route && !sc.planning_problems.empty()) {
    Route route = plan_route(net, sc.planning_problems.front(), sc.file);
    r.frame = std::move(route.reference);
    r.lanes = std::move(route.lanes);
    return r;
  }
  // Drop points closer than this to the previous one: a standing ego repeats its position.
  constexpr double kMinSpacingM = 0.05;
  std::vector<Vec2> pts;
  for (const EgoState& e : ego.states) {
    if (!pts.empty() && (e.position - pts.back()).norm() < kMinSpacingM) continue;
    pts.push_back(e.position);
    for (int l : net.lanes_at(e.position)) {
      const auto f = net.lane(l).frame.project(e.position);
      if (!f || std::cos(net.lane(l).frame.heading(f->s) - e.orientation_rad) <= 0) continue;
      if (std::find(r.lanes.begin(), r.lanes.end(), l) == r.lanes.end()) r.lanes.push_back(l);
    }
  }
  // A standing ego has no path: then there is no area of interest and no
  // phantom, but obstacles out of sight are still tracked.
  if (pts.size() >= 2) {
    try {
      r.frame = CurvilinearFrame(pts);
    } catch (const std::invalid_argument&) {
      r.lanes.clear();
    }
  }
  return r;
}

}  // namespace umbra
