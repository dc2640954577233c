#include "frames.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "umbra/geometry.hpp"
#include "umbra/polygon_occlusion.hpp"

namespace umbra::cli {
namespace {
// Circles are drawn as polygons with this many vertices.
constexpr int kCircleVertices = 32;
// Frames show the sensor disc plus this margin.
constexpr double kFrameMarginM = 10.0;
}  // namespace

void write_scene_frame(const std::string& out_dir, int step, const render::FrameScene& f) {
  char name[64];
  std::snprintf(name, sizeof name, "step_%04d.png", step);
  render::write_frame_png((std::filesystem::path(out_dir) / "frames" / name).string(), f,
                          render::view_around(f, kFrameMarginM));
}

render::FrameScene base_frame_scene(const Scenario& sc, const RoadNetwork& net, const std::vector<char>& visible,
                                    const EgoPath& ego, int k, double sensor_range_m) {
  render::FrameScene f;
  for (const Lane& l : net.lanes()) {
    f.road_polygons.push_back(l.polygon);
    f.road_walkable.push_back(l.walkable);
  }
  const int t = ego.steps[static_cast<std::size_t>(k)];
  for (std::size_t i = 0; i < sc.obstacles.size(); ++i) {
    for (const ShapePrimitive& p : sc.obstacles[i].footprint_at(t)) {
      std::vector<Vec2> poly;
      if (p.kind == ShapePrimitive::Kind::Circle) {
        for (int j = 0; j < kCircleVertices; ++j) {
          const double a = 2 * M_PI * j / kCircleVertices;
          poly.push_back(p.center + p.radius_m * Vec2(std::cos(a), std::sin(a)));
        }
      } else {
        poly = primitive_outline(p);
      }
      f.obstacles.push_back(poly);
      f.obstacle_visible.push_back(i < visible.size() && visible[i]);
    }
  }
  const EgoState& e = ego.states[static_cast<std::size_t>(k)];
  f.ego_position = e.position;
  f.ego_heading_rad = e.orientation_rad;
  f.sensor_range_m = sensor_range_m;
  f.route = ego.route;
  return f;
}

void add_sensor_fields(render::FrameScene& f, const OcclusionModel& model, const EgoState& e) {
  f.sensor_range_m = sensor_reach_m(model.config());
  for (const SensorMount& m : model.sensors()) {
    const SensorPose p = sensor_pose(e, m);
    f.sensors.push_back({p.position, p.heading_rad, m.range_m, m.fov_deg});
  }
}

render::FrameScene grid_frame_scene(const Scenario& sc, const RoadNetwork& net, const GridOcclusion& eng,
                                    const EgoPath& ego, int k, const StepResult& r) {
  render::FrameScene f = base_frame_scene(sc, net, eng.visible_obstacle(), ego, k, eng.config().sensor_range_m);
  const int t = ego.steps[static_cast<std::size_t>(k)];
  const EgoState& e = ego.states[static_cast<std::size_t>(k)];
  add_sensor_fields(f, eng, e);
  const double reach = f.sensor_range_m + kFrameMarginM;
  for (const LaneGrid& g : eng.grids()) {
    const Box2& b = net.lane(g.lane).box;
    if (b.hi.x() < e.position.x() - reach || b.lo.x() > e.position.x() + reach || b.hi.y() < e.position.y() - reach ||
        b.lo.y() > e.position.y() + reach)
      continue;
    for (int rr = 0; rr < g.rows; ++rr)
      for (int c = 0; c < g.cols; ++c) {
        const bool vis = eng.visible(g, rr, c), occ = eng.occluded(g, rr, c);
        if (!vis && !occ) continue;
        auto q = eng.cell_corners(g, rr, c);
        render::Quad quad{{q[0], q[1], q[2], q[3]}};
        (vis ? f.visible_cells : f.occluded_cells).push_back(quad);
      }
  }
  char title[160];
  std::snprintf(title, sizeof title, "step %d  t=%.1f s  visible %.0f m2  occluded %.0f m2  obstacles seen %d", t,
                t * sc.dt_s, r.visible_area_m2, r.occluded_area_m2, r.visible_obstacles);
  f.title = title;
  return f;
}

void write_step_frame(const std::string& out_dir, const Scenario& sc, const RoadNetwork& net,
                      const OcclusionModel& model, const EgoPath& ego, int k, const StepResult& r) {
  if (const auto* grid = dynamic_cast<const GridOcclusion*>(&model)) {
    write_scene_frame(out_dir, ego.steps[static_cast<std::size_t>(k)], grid_frame_scene(sc, net, *grid, ego, k, r));
    return;
  }
  const auto& pe = dynamic_cast<const PolygonOcclusion&>(model);
  render::FrameScene f = base_frame_scene(sc, net, pe.visible_obstacle(), ego, k, pe.config().sensor_range_m);
  add_sensor_fields(f, pe, ego.states[static_cast<std::size_t>(k)]);
  const int t = ego.steps[static_cast<std::size_t>(k)];
  f.visible_rings = pe.visible_rings();
  f.occluded_rings = pe.occluded_rings();
  char title[200];
  std::snprintf(title, sizeof title,
                "polygon variant  step %d  t=%.1f s  visible %.0f m2  occluded %.0f m2  obstacles seen %d", t,
                t * sc.dt_s, r.visible_area_m2, r.occluded_area_m2, r.visible_obstacles);
  f.title = title;
  char name[64];
  std::snprintf(name, sizeof name, "step_%04d.png", t);
  render::write_frame_png((std::filesystem::path(out_dir) / "frames" / name).string(), f,
                          render::view_around(f, kFrameMarginM));
}

void add_safety_layers(render::FrameScene& f, const SafetyModule& safety) {
  const Predictions& p = safety.predictions();
  for (const Agent& a : safety.agents()) {
    render::FrameScene::Agent r;
    r.phantom = a.phantom;
    const std::array<Vec2, 4> q = box_corners(a.position, a.orientation_rad, a.length_m, a.width_m);
    r.outline = {q.begin(), q.end()};
    for (int j = a.first_prediction; j < a.first_prediction + a.predictions; ++j) {
      std::vector<Vec2> path;
      for (int t = 0; t < p.steps; ++t) {
        const std::size_t k =
            static_cast<std::size_t>(j) * static_cast<std::size_t>(p.steps) + static_cast<std::size_t>(t);
        path.emplace_back(p.x[k], p.y[k]);
      }
      r.predictions.push_back(std::move(path));
    }
    f.agents.push_back(std::move(r));
  }
}

}  // namespace umbra::cli
