// Occluders for the grid engine: obstacle footprints of a scenario at a time
// step, and static structure from an OctoMap.
#include <cmath>
#include <fstream>

#include <octomap/OcTree.h>

#include "umbra/error.hpp"
#include "umbra/grid_engine.hpp"
#include "umbra/polygon_engine.hpp"

namespace umbra {
namespace {

void add_primitive(const ShapePrimitive& p, bool relative, const Obstacle::Pose* pose, const Vec2& origin,
                   std::int32_t id, Occluders& out) {
  double c = 1, s = 0;
  Vec2 t(0, 0);
  if (relative && pose) {
    c = std::cos(pose->orientation_rad);
    s = std::sin(pose->orientation_rad);
    t = pose->position;
  }
  auto world = [&](const Vec2& q) -> Vec2 { return Vec2(t.x() + c * q.x() - s * q.y(), t.y() + s * q.x() + c * q.y()) - origin; };
  auto seg = [&](const Vec2& a, const Vec2& b) {
    out.seg.insert(out.seg.end(), {static_cast<float>(a.x()), static_cast<float>(a.y()), static_cast<float>(b.x()),
                                   static_cast<float>(b.y())});
    out.seg_owner.push_back(id);
  };
  switch (p.kind) {
    case ShapePrimitive::Kind::Circle: {
      const Vec2 q = world(p.center);
      out.circ.insert(out.circ.end(), {static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(p.radius_m)});
      out.circ_owner.push_back(id);
      break;
    }
    case ShapePrimitive::Kind::Rectangle: {
      const double co = std::cos(p.orientation_rad), so = std::sin(p.orientation_rad);
      const Vec2 u(co * p.length_m / 2, so * p.length_m / 2), v(-so * p.width_m / 2, co * p.width_m / 2);
      const Vec2 q[4] = {world(p.center - u - v), world(p.center + u - v), world(p.center + u + v),
                         world(p.center - u + v)};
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

void reserve_for(const Scenario& sc, Occluders& o) {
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
  o.seg.reserve(4 * segs);
  o.seg_owner.reserve(segs);
  o.circ.reserve(3 * circles);
  o.circ_owner.reserve(circles);
}

void scenario_occluders(const Scenario& sc, int step, const GridEngine& eng, bool bicycles_occlude, Occluders& out,
                        Occluders& targets) {
  scenario_occluders(sc, step, eng.origin(), bicycles_occlude, out, targets);
}

void scenario_occluders(const Scenario& sc, int step, const PolygonEngine& eng, bool bicycles_occlude, Occluders& out,
                        Occluders& targets) {
  scenario_occluders(sc, step, eng.origin(), bicycles_occlude, out, targets);
}

void scenario_occluders(const Scenario& sc, int step, const Vec2& origin, bool bicycles_occlude, Occluders& out,
                        Occluders& targets) {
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

std::vector<std::array<Vec2, 2>> octomap_segments(const std::string& path, double sensor_height_m, double band_m) {
  octomap::OcTree tree(0.1);
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) throw InputError(path, 0, "cannot open OctoMap file");
  }
  if (!tree.readBinary(path)) throw InputError(path, 0, "not a readable OctoMap binary (.bt) file");
  std::vector<std::array<Vec2, 2>> segs;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    const double h = it.getSize() / 2.0;
    if (std::abs(it.getZ() - sensor_height_m) > band_m + h) continue;
    const double x = it.getX(), y = it.getY();
    const Vec2 q[4] = {{x - h, y - h}, {x + h, y - h}, {x + h, y + h}, {x - h, y + h}};
    for (int k = 0; k < 4; ++k) segs.push_back({q[k], q[(k + 1) % 4]});
  }
  return segs;
}

}  // namespace umbra
