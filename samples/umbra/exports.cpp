#include "exports.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "html_report.hpp"
#include "output_file.hpp"
#include "report.hpp"
#include "umbra/cell_polygons.hpp"
#include "umbra/polygon_occlusion.hpp"
#include "video.hpp"

namespace umbra::cli {
namespace {

ObstacleType obstacle_type_of(AgentType t) {
  switch (t) {
    case AgentType::Pedestrian: return ObstacleType::Pedestrian;
    case AgentType::Bicycle: return ObstacleType::Bicycle;
    case AgentType::Car: return ObstacleType::Car;
    case AgentType::Truck: return ObstacleType::Truck;
    case AgentType::Bus: return ObstacleType::Bus;
    case AgentType::Motorcycle: return ObstacleType::Motorcycle;
  }
  return ObstacleType::Unknown;
}

Json ring_json(const std::vector<Vec2>& ring) {
  Json r = Json::array();
  for (const Vec2& q : ring) r.push_back({q.x(), q.y()});
  return r;
}

// Shoelace area of a closed ring (absolute).
double ring_area(const std::vector<Vec2>& r) {
  double a = 0;
  for (std::size_t i = 0; i + 1 < r.size(); ++i) a += r[i].x() * r[i + 1].y() - r[i + 1].x() * r[i].y();
  return std::abs(a) / 2;
}

}  // namespace

ExportedAgent exported_agent(int step, const Agent& a, const Predictions& p) {
  ExportedAgent e;
  e.type = obstacle_type_of(a.type);
  e.length_m = a.length_m;
  e.width_m = a.width_m;
  e.first_step = step;
  for (int j = a.first_prediction; j < a.first_prediction + a.predictions; ++j) {
    std::vector<Obstacle::Pose> poses;
    for (int t = 0; t < p.steps; ++t) {
      const std::size_t i = static_cast<std::size_t>(j) * static_cast<std::size_t>(p.steps) + t;
      poses.push_back({Vec2(p.x[i], p.y[i]), std::atan2(p.sin_h[i], p.cos_h[i]), p.v[i]});
    }
    e.poses.push_back(std::move(poses));
  }
  return e;
}

void AgentExport::add_step(int step, const SafetyModule& safety) {
  for (const Agent& a : safety.agents())
    (a.phantom ? phantoms_ : tracked_).push_back(exported_agent(step, a, safety.predictions()));
}

void AgentExport::write(const std::string& source, const std::string& file) const {
  OutputFile out(file);
  write_commonroad_export(out.stream(), source, phantoms_, tracked_);
  out.commit();
}

struct AreaExport::Impl {
  Json features = Json::array();
};

AreaExport::AreaExport() : impl_(std::make_unique<Impl>()) {}
AreaExport::~AreaExport() = default;

void AreaExport::add_step(int step, double time_s, const GridOcclusion& grid) {
  for (const char* kind : {"visible", "occluded"}) {
    const bool vis = kind[0] == 'v';
    const std::vector<PolygonRings> polys =
        union_of_polygons(vis ? visible_cell_polygons(grid) : occluded_cell_polygons(grid));
    Json coords = Json::array();
    double area = 0;
    for (const PolygonRings& p : polys) {
      Json rings = Json::array();
      for (std::size_t k = 0; k < p.size(); ++k) {
        rings.push_back(ring_json(p[k]));
        area += (k == 0 ? 1 : -1) * ring_area(p[k]);  // the shell, less its holes
      }
      coords.push_back(std::move(rings));
    }
    Json f;
    f["type"] = "Feature";
    f["properties"] = {{"step", step}, {"time_s", json_number(time_s)}, {"kind", kind}, {"area_m2", json_number(area)}};
    f["geometry"] = {{"type", "MultiPolygon"}, {"coordinates", std::move(coords)}};
    impl_->features.push_back(std::move(f));
  }
}

void AreaExport::write(const std::string& file) const {
  Json j;
  j["type"] = "FeatureCollection";
  j["features"] = impl_->features;
  OutputFile out(file);
  out.stream() << j.dump(-1, ' ', false, Json::error_handler_t::replace) << "\n";
  out.commit();
}

void write_report_and_video(const std::string& out_dir, bool report, const std::string& video) {
  if (report) {
    write_html_report(out_dir);
    std::printf("wrote %s/report.html\n", out_dir.c_str());
  }
  if (!video.empty()) {
    encode_video(std::filesystem::path(out_dir) / "frames", video,
                 real_time_fps(read_steps_csv(std::filesystem::path(out_dir) / "steps.csv")));
    std::printf("wrote %s\n", video.c_str());
  }
}

void write_solution(const std::string& file, const Scenario& sc, const DriveResult& r, double planning_s) {
  SolutionTrajectory t;
  t.scenario_id = sc.benchmark_id.empty() ? std::filesystem::path(sc.file).stem().string() : sc.benchmark_id;
  if (!sc.version.empty()) t.version = sc.version;
  t.planning_problem = sc.planning_problems.empty() ? 0 : sc.planning_problems.front().id;
  t.computation_time_s = planning_s;
  for (const DriveStep& s : r.steps) {
    t.time_steps.push_back(s.step);
    t.x.push_back(s.x);
    t.y.push_back(s.y);
    t.orientation_rad.push_back(s.orientation_rad);
    t.velocity_mps.push_back(s.velocity_mps);
  }
  OutputFile out(file);
  write_commonroad_solution(out.stream(), t);
  out.commit();
}

}  // namespace umbra::cli
