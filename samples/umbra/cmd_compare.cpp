// umbra compare SCENARIO...: the grid and the polygon variant on the same ego
// path and the same occluders, step by step: occluded and visible areas, the
// IoU of the visible areas, and the time per step of each. With --sweep, one
// grid per resolution against the one polygon run.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>

#include "commands.hpp"
#include "frames.hpp"
#include "inputs.hpp"
#include "options.hpp"
#include "output_file.hpp"
#include "report.hpp"
#include "umbra/cell_polygons.hpp"
#include "umbra/commonroad.hpp"
#include "umbra/config_yaml.hpp"
#include "umbra/ego_csv.hpp"
#include "umbra/ego_path.hpp"
#include "umbra/error.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/polygon_occlusion.hpp"
#include "umbra/replay.hpp"
#include "umbra/road_network.hpp"

namespace umbra::cli {
namespace {

const char* kCompareHelp =
    "usage: umbra compare SCENARIO... [options]\n"
    "\n"
    "Runs the grid and the polygon variant on the same ego path and prints per\n"
    "scenario: steps; summed occluded area in range of each and their relative\n"
    "difference; the same for the visible area; per-step IoU of the visible areas\n"
    "(mean, min); p50/p99 step time of each and the speed ratio polygon/grid.\n"
    "\n"
    "options:\n"
    "  --resolution M         grid cell size in metres (default 0.25)\n"
    "  --sweep M1,M2,...      one grid per resolution instead (e.g. 1,0.5,0.25,0.1)\n"
    "  --ego route|FILE.csv   ego motion, as for umbra run (default route)\n"
    "%s"  // InputOptions::help
    "  --steps N              at most N steps per scenario\n"
    "  --threads N            grid worker threads (default: all cores; the polygon\n"
    "                         variant runs on one)\n"
    "  --config FILE.yaml     every parameter (see umbra config); options override it\n"
    "  --profile P            paper (default: the reference's semantics) or strict\n"
    "                         (umbra's stricter choices; umbra config --parity lists them)\n"
    "  --out DIR              write DIR/compare.csv (one row per scenario and\n"
    "                         resolution); with --sweep also DIR/sweep_accuracy.png\n"
    "                         and DIR/sweep_speed.png\n"
    "  -h, --help             this help\n";

struct Options {
  std::vector<std::string> scenarios;
  std::vector<double> resolutions;
  std::string ego = "route";
  InputOptions in;
  int steps = -1;
  std::string out;
  EngineConfig cfg;
};

Options parse(const Args& args) {
  Options o;
  OptionSet set("compare");
  CLI::App& app = set.app();
  set.add_profile_and_config(o.cfg);  // first: the other options override them
  app.add_option("scenario", o.scenarios)->required();
  CLI::Option* res = app.add_option("--resolution", o.cfg.resolution_m)->check(positive_number());
  app.add_option("--sweep", o.resolutions)
      ->delimiter(',')
      ->allow_extra_args(false)
      ->check(positive_number())
      ->excludes(res);
  CLI::Option* ego = app.add_option("--ego", o.ego);
  o.in.add_to(app);
  app.add_option("--steps", o.steps)->check(whole_number(0, kMaxSteps));
  app.add_option("--threads", o.cfg.threads)->check(whole_number(0, std::numeric_limits<int>::max()));
  app.add_option("--out", o.out);
  set.parse(args);
  if (o.in.ego_obstacle && ego->count() > 0) throw UsageError("--ego and --ego-obstacle both give the ego's motion");
  if (o.resolutions.empty()) o.resolutions.push_back(o.cfg.resolution_m);
  return o;
}

double rel_diff(double a, double ref) { return ref != 0 ? (a - ref) / ref : (a == 0 ? 0.0 : INFINITY); }

// One grid resolution against the polygon run of one scenario.
struct Row {
  std::string scenario;
  double resolution_m = 0;
  int steps = 0;
  double grid_occ = 0, poly_occ = 0, grid_vis = 0, poly_vis = 0;
  double iou_sum = 0, iou_min = 1;
  std::vector<double> grid_us, poly_us;
};

void add_step(Row& r, const StepResult& g, const StepResult& p, const PolygonOcclusion& poly,
              const GridOcclusion& grid) {
  ++r.steps;
  r.grid_occ += g.occluded_area_m2;
  r.poly_occ += p.occluded_area_m2;
  r.grid_vis += g.visible_area_m2;
  r.poly_vis += p.visible_area_m2;
  r.grid_us.push_back(g.step_us);
  r.poly_us.push_back(p.step_us);
  // IoU of the grid's visible cells (as polygons) and the polygon variant's
  // visible road; both empty counts as agreement.
  const VisibleOverlap ov = poly.visible_overlap(visible_cell_polygons(grid));
  const double uni = ov.set_m2 + p.visible_area_m2 - ov.intersection_m2;
  const double iou = uni > 0 ? ov.intersection_m2 / uni : 1.0;
  r.iou_sum += iou;
  r.iou_min = std::min(r.iou_min, iou);
}

std::vector<Row> compare_scenario(const std::string& file, const Options& o) {
  Inputs inputs = load_inputs(file, o.in, o.cfg);
  const Scenario& sc = inputs.scenario;
  const RoadNetwork net(sc);
  const EgoPath ego = inputs.ego_path    ? *inputs.ego_path
                      : o.ego == "route" ? ego_along_route(sc, net)
                                         : read_ego_csv(o.ego);
  int steps = static_cast<int>(ego.states.size());
  if (o.steps >= 0) steps = std::min(steps, o.steps);
  PolygonOcclusion poly(net, o.cfg, sc.dt_s, file);
  poly.set_static_segments(inputs.static_segments);
  Replay poly_replay(sc, poly);
  // One grid per resolution, each stepped on the polygon replay's outlines
  // (both models share the local frame, so one set feeds all).
  std::vector<std::unique_ptr<GridOcclusion>> grids;
  std::vector<Row> rows;
  for (double res : o.resolutions) {
    EngineConfig c = o.cfg;
    c.resolution_m = res;
    grids.push_back(std::make_unique<GridOcclusion>(net, c, sc.dt_s, file));
    grids.back()->set_obstacle_capacity(sc.obstacles.size());
    grids.back()->set_static_segments(inputs.static_segments);
    Row r;
    r.scenario = file;
    r.resolution_m = res;
    r.steps = 0;  // counted by add_step: the module's steps (cadence_steps)
    rows.push_back(r);
  }
  for (int k = 0; k < steps; ++k) {
    const EgoState& e = ego.states[static_cast<std::size_t>(k)];
    const int t = ego.steps[static_cast<std::size_t>(k)];
    const StepResult p = poly_replay.step(t, e);
    if (!poly_replay.ran()) continue;  // cadence_steps: both variants run on the module's steps only
    for (std::size_t i = 0; i < grids.size(); ++i)
      add_step(rows[i], grids[i]->step(t, e, poly_replay.occluders(), poly_replay.targets()), p, poly, *grids[i]);
  }
  return rows;
}

}  // namespace

int cmd_compare(const Args& args) {
  Options o;
  const std::string help = with_input_help(kCompareHelp);
  if (const auto stop = parse_or_exit([&] { o = parse(args); }, help.c_str())) return *stop;
  namespace fs = std::filesystem;
  std::unique_ptr<OutputFile> csv_file;  // renamed into place when every scenario is done
  if (!o.out.empty()) {
    make_output_dir(o.out);
    csv_file = std::make_unique<OutputFile>(fs::path(o.out) / "compare.csv");
    csv_file->stream()
        << "scenario,resolution_m,steps,grid_sum_occluded_m2,polygon_sum_occluded_m2,occluded_rel_diff,"
           "grid_sum_visible_m2,polygon_sum_visible_m2,visible_rel_diff,iou_mean,iou_min,grid_step_us_p50,"
           "grid_step_us_p99,polygon_step_us_p50,polygon_step_us_p99,speed_ratio\n";
  }
  std::vector<std::vector<double>> vis_err(o.scenarios.size()), ratio(o.scenarios.size());
  for (std::size_t si = 0; si < o.scenarios.size(); ++si) {
    for (const Row& r : compare_scenario(o.scenarios[si], o)) {
      const double gp50 = percentile(r.grid_us, 0.5), gp99 = percentile(r.grid_us, 0.99);
      const double pp50 = percentile(r.poly_us, 0.5), pp99 = percentile(r.poly_us, 0.99);
      const double sp = gp50 > 0 ? pp50 / gp50 : 0;
      const double iou_mean = r.steps > 0 ? r.iou_sum / r.steps : 1.0;
      const double iou_min = r.steps > 0 ? r.iou_min : 1.0;
      const double docc = rel_diff(r.grid_occ, r.poly_occ), dvis = rel_diff(r.grid_vis, r.poly_vis);
      std::printf(
          "%s at %.3g m: %d steps; occluded in range (summed) grid %.1f m2, polygon %.1f m2 (%+.2f%%); "
          "visible grid %.1f m2, polygon %.1f m2 (%+.2f%%); IoU mean %.4f, min %.4f; step p50/p99 grid "
          "%.0f/%.0f us, polygon %.0f/%.0f us; polygon/grid %.1fx\n",
          r.scenario.c_str(), r.resolution_m, r.steps, r.grid_occ, r.poly_occ, 100 * docc, r.grid_vis, r.poly_vis,
          100 * dvis, iou_mean, iou_min, gp50, gp99, pp50, pp99, sp);
      std::fflush(stdout);
      vis_err[si].push_back(100 * std::abs(dvis));
      ratio[si].push_back(sp);
      if (csv_file) {
        char line[512];  // numbers only: the path goes in as a CSV field of any length
        std::snprintf(line, sizeof line, ",%g,%d,%.3f,%.3f,%.6f,%.3f,%.3f,%.6f,%.6f,%.6f,%.1f,%.1f,%.1f,%.1f,%.2f\n",
                      r.resolution_m, r.steps, r.grid_occ, r.poly_occ, docc, r.grid_vis, r.poly_vis, dvis, iou_mean,
                      iou_min, gp50, gp99, pp50, pp99, sp);
        csv_file->stream() << csv_field(r.scenario) << line;
      }
    }
  }
  if (csv_file) csv_file->commit();
  if (!o.out.empty() && o.resolutions.size() > 1) {
    std::vector<render::Series> acc, spd;
    for (std::size_t si = 0; si < o.scenarios.size(); ++si) {
      const std::string name = fs::path(o.scenarios[si]).stem().string();
      acc.push_back({name, vis_err[si]});
      spd.push_back({name, ratio[si]});
    }
    render::write_line_plot_png((fs::path(o.out) / "sweep_accuracy.png").string(),
                                "Grid visible area vs polygon variant (summed over each scenario)", "resolution (m)",
                                "|relative difference| (%)", o.resolutions, acc);
    render::write_line_plot_png((fs::path(o.out) / "sweep_speed.png").string(), "Median step time, polygon / grid",
                                "resolution (m)", "speed ratio", o.resolutions, spd);
  }
  if (!o.out.empty())
    std::printf("wrote %s/compare.csv%s\n", o.out.c_str(),
                o.resolutions.size() > 1 ? ", sweep_accuracy.png and sweep_speed.png" : "");
  return 0;
}

}  // namespace umbra::cli
