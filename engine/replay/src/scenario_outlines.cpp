// A scenario's obstacles at a time step as outlines: the occluders and the
// visibility targets of an occlusion model.
#include <cmath>

#include "umbra/geometry.hpp"
#include "umbra/replay.hpp"

namespace umbra {
namespace {

void add_primitive(const ShapePrimitive& p, bool relative, const Obstacle::Pose* pose, const Vec2& origin,
                   std::int32_t id, Outlines& out) {
  double c = 1, s = 0;
  Vec2 t(0, 0);
  if (relative && pose) {
    c = std::cos(pose->orientation_rad);
    s = std::sin(pose->orientation_rad);
    t = pose->position;
  }
  auto world = [&](const Vec2& q) -> Vec2 {
    return Vec2(t.x() + c * q.x() - s * q.y(), t.y() + s * q.x() + c * q.y()) - origin;
  };
  auto seg = [&](const Vec2& a, const Vec2& b) {
    out.segments.push_back({static_cast<float>(a.x()), static_cast<float>(a.y()), static_cast<float>(b.x()),
                            static_cast<float>(b.y()), id});
  };
  switch (p.kind) {
    case ShapePrimitive::Kind::Circle: {
      const Vec2 q = world(p.center);
      out.circles.push_back({static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(p.radius_m), id});
      break;
    }
    case ShapePrimitive::Kind::Rectangle: {
      std::array<Vec2, 4> q = box_corners(p.center, p.orientation_rad, p.length_m, p.width_m);
      for (Vec2& corner : q) corner = world(corner);
      for (int k = 0; k < 4; ++k) seg(q[k], q[(k + 1) % 4]);
      break;
    }
    case ShapePrimitive::Kind::Polygon: {
      const std::size_t n = p.points.size();
      for (std::size_t k = 0; k < n; ++k) seg(world(p.points[k]), world(p.points[(k + 1) % n]));
      break;
    }
  }
}

std::size_t edges_of(const Shape& s) {
  std::size_t n = 0;
  for (const ShapePrimitive& p : s) n += p.kind == ShapePrimitive::Kind::Polygon ? p.points.size() : 4;
  return n;
}

}  // namespace

void reserve_for(const Scenario& sc, Outlines& o) {
  std::size_t segs = 0, circles = 0;
  for (const Obstacle& ob : sc.obstacles) {
    std::size_t e = edges_of(ob.shape), c = 0;
    for (const ShapePrimitive& p : ob.shape) c += p.kind == ShapePrimitive::Kind::Circle;
    for (const Occupancy& oc : ob.occupancy_set) {
      e = std::max(e, edges_of(oc.shape));
      std::size_t cc = 0;
      for (const ShapePrimitive& p : oc.shape) cc += p.kind == ShapePrimitive::Kind::Circle;
      c = std::max(c, cc);
    }
    segs += e;
    circles += c;
  }
  o.reserve(segs, circles);
}

void scenario_occluders(const Scenario& sc, int step, const OcclusionModel& model, Outlines& out, Outlines& targets) {
  scenario_occluders(sc, step, model.origin(), model.config().bicycles_occlude, out, targets);
}

void scenario_occluders(const Scenario& sc, int step, const Vec2& origin, bool bicycles_occlude, Outlines& out,
                        Outlines& targets) {
  out.clear();
  targets.clear();
  for (std::size_t i = 0; i < sc.obstacles.size(); ++i) {
    const Obstacle& o = sc.obstacles[i];
    const auto id = static_cast<std::int32_t>(i);
    const bool occludes = bicycles_occlude || o.type != ObstacleType::Bicycle;
    if (auto pose = o.pose_at(step)) {
      for (const ShapePrimitive& p : o.shape) {
        if (occludes) add_primitive(p, true, &*pose, origin, id, out);
        add_primitive(p, true, &*pose, origin, id, targets);
      }
      continue;
    }
    if (step < o.first_step() || step > o.last_step()) continue;
    for (const Occupancy& oc : o.occupancy_set) {
      if (!oc.time_step.contains(step)) continue;
      for (const ShapePrimitive& p : oc.shape) {
        if (occludes) add_primitive(p, false, nullptr, origin, id, out);
        add_primitive(p, false, nullptr, origin, id, targets);
      }
      break;
    }
  }
}

}  // namespace umbra
