#include "variant.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "run_io.hpp"
#ifdef UMBRA_HAVE_RENDER
#include "render.hpp"
#include "umbra/geometry.hpp"
#endif

namespace umbra::cli {

void check_variant(const std::string& v) {
  if (v != "grid" && v != "polygon") throw UsageError("--variant takes grid or polygon, got '" + v + "'");
}

VariantEngine::VariantEngine(const std::string& variant, const RoadNetwork& net, const EngineConfig& cfg, double dt_s,
                             const std::string& file)
    : variant_(variant) {
  check_variant(variant);
  if (variant == "grid") grid_ = std::make_unique<GridEngine>(net, cfg, dt_s, file);
  else poly_ = std::make_unique<PolygonEngine>(net, cfg, dt_s, file);
}

void VariantEngine::set_static_segments(const std::vector<std::array<Vec2, 2>>& segments) {
  if (grid_) grid_->set_static_segments(segments);
  else poly_->set_static_segments(segments);
}

void VariantEngine::set_obstacle_capacity(std::size_t n) {
  if (grid_) grid_->set_obstacle_capacity(n);
  else poly_->set_obstacle_capacity(n);
}

void scenario_occluders(const Scenario& sc, int step, const VariantEngine& eng, bool bicycles_occlude, Occluders& out,
                        Occluders& targets) {
  scenario_occluders(sc, step, eng.origin(), bicycles_occlude, out, targets);
}

std::vector<std::vector<Vec2>> visible_cell_polygons(const GridEngine& eng) {
  std::vector<std::vector<Vec2>> out;
  struct Strip {
    int c0, c1, r0, r1;
  };
  for (const LaneGrid& g : eng.grids()) {
    auto flush = [&](const Strip& s) {
      std::vector<Vec2> ring;
      for (int r = s.r0; r <= s.r1; ++r) ring.push_back(eng.cell_corners(g, r, s.c0)[0]);
      ring.push_back(eng.cell_corners(g, s.r1, s.c0)[1]);
      ring.push_back(eng.cell_corners(g, s.r1, s.c1)[2]);
      for (int r = s.r1; r >= s.r0; --r) ring.push_back(eng.cell_corners(g, r, s.c1)[3]);
      out.push_back(std::move(ring));
    };
    std::vector<Strip> open, next;
    for (int r = 0; r < g.rows; ++r) {
      next.clear();
      for (int c = 0; c < g.cols;) {
        if (!eng.visible(g, r, c)) {
          ++c;
          continue;
        }
        int c1 = c;
        while (c1 + 1 < g.cols && eng.visible(g, r, c1 + 1)) ++c1;
        Strip s{c, c1, r, r};
        for (Strip& o : open)
          if (o.c0 == c && o.c1 == c1 && o.r1 == r - 1) {
            s.r0 = o.r0;
            o.r1 = -1;  // continued
          }
        next.push_back(s);
        c = c1 + 1;
      }
      for (const Strip& o : open)
        if (o.r1 >= 0) flush(o);
      std::swap(open, next);
    }
    for (const Strip& o : open) flush(o);
  }
  return out;
}

#ifdef UMBRA_HAVE_RENDER
namespace {
constexpr int kCircleVertices = 32;   // obstacle circles drawn as polygons
constexpr double kFrameMarginM = 10.0;  // frames show the sensor disc plus this
}  // namespace

void write_step_frame(const std::string& out_dir, const Scenario& sc, const RoadNetwork& net, const VariantEngine& eng,
                      const EgoPath& ego, int k, const StepResult& r) {
  if (eng.grid()) {
    write_step_frame(out_dir, sc, net, *eng.grid(), ego, k, r);
    return;
  }
  const PolygonEngine& pe = *eng.polygon();
  render::FrameScene f = base_frame_scene(sc, net, pe.visible_obstacle(), ego, k, pe.config().sensor_range_m);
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
#endif

}  // namespace umbra::cli
