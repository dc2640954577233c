#include "safety_view.hpp"

#include <algorithm>
#include <cmath>


namespace umbra::cli {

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

std::vector<Vec2> box_outline(const Vec2& c, double heading_rad, double length_m, double width_m) {
  const Vec2 u(std::cos(heading_rad), std::sin(heading_rad)), v(-u.y(), u.x());
  const double hl = 0.5 * length_m, hw = 0.5 * width_m;
  return {c - hl * u - hw * v, c + hl * u - hw * v, c + hl * u + hw * v, c - hl * u + hw * v};
}

#ifdef UMBRA_HAVE_RENDER
void add_safety_layers(render::FrameScene& f, const SafetyModule& safety) {
  const Predictions& p = safety.predictions();
  for (const Agent& a : safety.agents()) {
    render::FrameScene::Agent r;
    r.phantom = a.phantom;
    r.outline = box_outline(a.position, a.orientation_rad, a.length_m, a.width_m);
    for (int j = a.first_prediction; j < a.first_prediction + a.predictions; ++j) {
      std::vector<Vec2> path;
      for (int t = 0; t < p.steps; ++t) {
        const std::size_t k = static_cast<std::size_t>(j) * static_cast<std::size_t>(p.steps) + static_cast<std::size_t>(t);
        path.emplace_back(p.x[k], p.y[k]);
      }
      r.predictions.push_back(std::move(path));
    }
    f.agents.push_back(std::move(r));
  }
}
#endif

}  // namespace umbra::cli
