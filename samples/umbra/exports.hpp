// What `umbra run` and `drive` export besides their CSV and JSON: the
// scenario with each step's phantoms and tracked obstacles (CommonRoad XML),
// the visible and occluded areas per step (GeoJSON), and the driven
// trajectory as a CommonRoad solution.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "umbra/closed_loop.hpp"
#include "umbra/commonroad_writer.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/safety.hpp"

namespace umbra::cli {

// One agent of the safety module at `step` with its predictions as poses
// (prediction k of the agent, step t of the horizon: poses[k][t]).
ExportedAgent exported_agent(int step, const Agent& a, const Predictions& p);

// Collects, step by step, the safety module's phantoms and tracked agents
// with their predictions (step 0 of a prediction is the step itself).
class AgentExport {
 public:
  void add_step(int step, const SafetyModule& safety);
  // Writes the scenario `source` with them to `file` (temporary name, then renamed).
  void write(const std::string& source, const std::string& file) const;
  std::size_t phantoms() const { return phantoms_.size(); }
  std::size_t tracked() const { return tracked_.size(); }

 private:
  std::vector<ExportedAgent> phantoms_, tracked_;
};

// Collects, step by step, the visible and occluded cells as polygons (the
// union of the cells, in world coordinates) and writes them as one GeoJSON
// FeatureCollection: a MultiPolygon feature per step and kind, with the
// properties step, time_s, kind ("visible" or "occluded") and area_m2.
class AreaExport {
 public:
  AreaExport();
  ~AreaExport();
  void add_step(int step, double time_s, const GridOcclusion& grid);
  void write(const std::string& file) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// After a run or drive wrote `out_dir`: its report.html (`report`) and the
// video of its frames (`video` not empty), each announced on stdout.
void write_report_and_video(const std::string& out_dir, bool report, const std::string& video);

// The drive's trajectory as a CommonRoad solution of the scenario's first
// planning problem, written to `file`.
void write_solution(const std::string& file, const Scenario& sc, const DriveResult& r, double planning_s);

}  // namespace umbra::cli
