#include "umbra/scenario.hpp"

#include <algorithm>
#include <cctype>
#include <climits>
#include <cmath>

namespace umbra {

const char* to_string(LaneletType t) {
  switch (t) {
    case LaneletType::Urban: return "urban";
    case LaneletType::Country: return "country";
    case LaneletType::Highway: return "highway";
    case LaneletType::Interstate: return "interstate";
    case LaneletType::Intersection: return "intersection";
    case LaneletType::Sidewalk: return "sidewalk";
    case LaneletType::Crosswalk: return "crosswalk";
    case LaneletType::BusLane: return "busLane";
    case LaneletType::BicycleLane: return "bicycleLane";
    case LaneletType::DriveWay: return "driveWay";
    case LaneletType::MainCarriageWay: return "mainCarriageWay";
    case LaneletType::AccessRamp: return "accessRamp";
    case LaneletType::ExitRamp: return "exitRamp";
    case LaneletType::Shoulder: return "shoulder";
    case LaneletType::BusStop: return "busStop";
    case LaneletType::Unknown: return "unknown";
  }
  return "unknown";
}
const char* to_string(LineMarking m) {
  switch (m) {
    case LineMarking::Dashed: return "dashed";
    case LineMarking::Solid: return "solid";
    case LineMarking::BroadDashed: return "broad_dashed";
    case LineMarking::BroadSolid: return "broad_solid";
    case LineMarking::NoMarking: return "no_marking";
    case LineMarking::Unknown: return "unknown";
  }
  return "unknown";
}
const char* to_string(ObstacleRole r) {
  switch (r) {
    case ObstacleRole::Static: return "static";
    case ObstacleRole::Dynamic: return "dynamic";
    case ObstacleRole::Environment: return "environment";
  }
  return "static";
}
const char* to_string(ObstacleType t) {
  switch (t) {
    case ObstacleType::Unknown: return "unknown";
    case ObstacleType::Car: return "car";
    case ObstacleType::Truck: return "truck";
    case ObstacleType::Bus: return "bus";
    case ObstacleType::Bicycle: return "bicycle";
    case ObstacleType::Pedestrian: return "pedestrian";
    case ObstacleType::PriorityVehicle: return "priorityVehicle";
    case ObstacleType::ParkedVehicle: return "parkedVehicle";
    case ObstacleType::ConstructionZone: return "constructionZone";
    case ObstacleType::Train: return "train";
    case ObstacleType::RoadBoundary: return "roadBoundary";
    case ObstacleType::Motorcycle: return "motorcycle";
    case ObstacleType::Taxi: return "taxi";
    case ObstacleType::Building: return "building";
    case ObstacleType::Pillar: return "pillar";
    case ObstacleType::MedianStrip: return "medianStrip";
  }
  return "unknown";
}

std::optional<ObstacleType> obstacle_type_from_string(const std::string& name) {
  auto lower = [](std::string v) {
    for (char& c : v) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return v;
  };
  const std::string want = lower(name);
  for (int i = 0; i <= static_cast<int>(ObstacleType::MedianStrip); ++i) {
    const auto t = static_cast<ObstacleType>(i);
    if (lower(to_string(t)) == want) return t;
  }
  return std::nullopt;
}

bool Lanelet::has_type(LaneletType t) const { return std::find(types.begin(), types.end(), t) != types.end(); }

int Obstacle::first_step() const {
  int t = initial_state.time_step ? static_cast<int>(initial_state.time_step->lo) : 0;
  if (!occupancy_set.empty() && trajectory.empty() && role == ObstacleRole::Dynamic)
    t = std::min(t, static_cast<int>(occupancy_set.front().time_step.lo));
  return t;
}

int Obstacle::last_step() const {
  if (role != ObstacleRole::Dynamic) return INT_MAX;
  int t = first_step();
  if (!trajectory.empty()) t = std::max(t, static_cast<int>(trajectory.back().time_step->hi));
  for (const Occupancy& o : occupancy_set) t = std::max(t, static_cast<int>(o.time_step.hi));
  return t;
}

std::optional<Obstacle::Pose> Obstacle::pose_at(int step) const {
  auto pose_of = [](const State& s) {
    return Pose{*s.position, s.orientation_rad ? s.orientation_rad->mid() : 0.0,
                s.velocity_mps ? s.velocity_mps->mid() : 0.0};
  };
  if (step < first_step() || step > last_step()) return std::nullopt;
  if (role != ObstacleRole::Dynamic || trajectory.empty()) {
    if (role == ObstacleRole::Dynamic && !occupancy_set.empty()) return std::nullopt;
    return pose_of(initial_state);
  }
  const int t0 = static_cast<int>(initial_state.time_step->lo);
  if (step <= t0) return pose_of(initial_state);
  // Trajectory states are strictly increasing in time; interpolate over gaps.
  auto it = std::lower_bound(trajectory.begin(), trajectory.end(), step,
                             [](const State& s, int t) { return s.time_step->lo < t; });
  if (it == trajectory.end()) return std::nullopt;
  if (static_cast<int>(it->time_step->lo) == step) return pose_of(*it);
  const State& b = *it;
  if (std::binary_search(implausible_gap_ends.begin(), implausible_gap_ends.end(), static_cast<int>(b.time_step->lo)))
    return std::nullopt;
  const State& a = it == trajectory.begin() ? initial_state : *(it - 1);
  const double ta = a.time_step->lo, tb = b.time_step->lo;
  const double w = (step - ta) / (tb - ta);
  Pose pa = pose_of(a), pb = pose_of(b);
  double dth = std::remainder(pb.orientation_rad - pa.orientation_rad, 2.0 * M_PI);
  return Pose{pa.position + w * (pb.position - pa.position), pa.orientation_rad + w * dth,
              pa.velocity_mps + w * (pb.velocity_mps - pa.velocity_mps)};
}

Shape Obstacle::footprint_at(int step) const {
  Shape out;
  if (auto pose = pose_at(step)) {
    const double c = std::cos(pose->orientation_rad), s = std::sin(pose->orientation_rad);
    auto to_world = [&](const Vec2& p) {
      return Vec2(pose->position.x() + c * p.x() - s * p.y(), pose->position.y() + s * p.x() + c * p.y());
    };
    for (ShapePrimitive p : shape) {
      p.center = to_world(p.center);
      p.orientation_rad += pose->orientation_rad;
      for (Vec2& q : p.points) q = to_world(q);
      out.push_back(std::move(p));
    }
    return out;
  }
  if (step < first_step() || step > last_step()) return out;
  for (const Occupancy& o : occupancy_set)
    if (o.time_step.contains(step)) return o.shape;
  return out;
}

const Lanelet* Scenario::find_lanelet(Id id) const {
  for (const Lanelet& l : lanelets)
    if (l.id == id) return &l;
  return nullptr;
}
const Obstacle* Scenario::find_obstacle(Id id) const {
  for (const Obstacle& o : obstacles)
    if (o.id == id) return &o;
  return nullptr;
}
int Scenario::last_step() const {
  int t = 0;
  for (const Obstacle& o : obstacles)
    if (o.role == ObstacleRole::Dynamic) t = std::max(t, o.last_step());
  for (const PlanningProblem& p : planning_problems)
    for (const State& g : p.goal_states)
      if (g.time_step) t = std::max(t, static_cast<int>(g.time_step->hi));
  return t;
}

}  // namespace umbra
