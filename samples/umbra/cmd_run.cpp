// umbra run [SCENARIO]: replay a scenario step by step with an occlusion
// model and write what the ego saw and what stayed occluded.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>

#include "commands.hpp"
#include "exports.hpp"
#include "frames.hpp"
#include "html_report.hpp"
#include "inputs.hpp"
#include "models.hpp"
#include "options.hpp"
#include "output_file.hpp"
#include "report.hpp"
#include "umbra/commonroad.hpp"
#include "umbra/config_yaml.hpp"
#include "umbra/ego_csv.hpp"
#include "umbra/ego_path.hpp"
#include "umbra/error.hpp"
#include "umbra/replay.hpp"
#include "umbra/road_network.hpp"
#include "umbra/safety.hpp"
#include "video.hpp"

namespace umbra::cli {
namespace {

const char* kRunHelp =
    "usage: umbra run [SCENARIO] [options]\n"
    "\n"
    "Replays a CommonRoad scenario (or a Lanelet2 map) with the grid engine: per step\n"
    "the visible area, the occluded area (tracked) and the visible obstacles. Without\n"
    "SCENARIO it runs the bundled T-junction with a parked truck\n"
    "(samples/scenarios/umbra_t_junction.xml).\n"
    "\n"
    "options:\n"
    "  --ego route|FILE.csv   ego motion: along the planning problem's route at its\n"
    "                         initial speed (>= 1 m/s; default), or a CSV with columns\n"
    "                         step,x,y,orientation,velocity (vehicle centre, radians)\n"
    "  --steps N              at most N steps\n"
    "  --variant grid|polygon the grid engine (default) or the exact-polygon variant\n"
    "  --resolution M         cell size in metres (default 0.25)\n"
    "  --sensor-range M       sensor range in metres (default 60)\n"
    "  --sensor-fov DEG       field of view in degrees (default 360)\n"
    "  --tracking on|off      occlusion tracking (default on)\n"
    "  --update-every K       tracking update every K steps (default 1; the reference uses 3)\n"
    "  --safety on|off        tracked obstacles, phantoms and the risk of the ego's path\n"
    "                         (default on; grid variant only)\n"
    "  --rmax R               risk threshold R_max (default 0.10)\n"
    "%s"  // InputOptions::help
    "  --threads N            worker threads (default: all cores)\n"
    "  --config FILE.yaml     every parameter (see umbra config); options override it\n"
    "  --profile P            paper (default: the reference's semantics) or strict\n"
    "                         (umbra's stricter choices; umbra config --parity lists them)\n"
    "  --cadence K            the whole module (and replanning) every K steps (default 1)\n"
    "  --out DIR              write DIR/steps.csv and DIR/summary.json\n"
    "  --frames               also write DIR/frames/step_NNNN.png and DIR/occluded_area.png\n"
    "  --report               also write DIR/report.html (umbra report DIR; implies --frames)\n"
    "  --video FILE.mp4       also encode the frames with ffmpeg (implies --frames)\n"
    "  --export-commonroad FILE.xml\n"
    "                         a copy of the scenario with each step's phantoms as\n"
    "                         <phantomObstacle> and the obstacles tracked out of sight\n"
    "                         as dynamic obstacles with their predictions (grid variant)\n"
    "  --export-areas FILE.geojson\n"
    "                         the visible and occluded areas of every step as polygons\n"
    "  Options take --name value or --name=value.\n"
    "  -h, --help             this help\n";

// More warnings than this are summarised in one line.
constexpr std::size_t kMaxWarningsShown = 5;

struct Options : OutputOptions {
  std::string scenario = UMBRA_DEFAULT_SCENARIO;
  std::string ego = "route";
  std::string variant = "grid";
  int steps = -1;
  InputOptions in;
  bool safety = true;
  std::string export_commonroad, export_areas;
  std::string config_file;
  EngineConfig cfg;
};

Options parse(const Args& args) {
  Options o;
  OptionSet set("run");
  CLI::App& app = set.app();
  set.add_profile_and_config(o.cfg, &o.config_file);  // first: the other options override them
  app.add_option("scenario", o.scenario);
  CLI::Option* ego = app.add_option("--ego", o.ego);
  app.add_option("--steps", o.steps)->check(whole_number(0, kMaxSteps));
  app.add_option("--variant", o.variant)->check(CLI::IsMember({"grid", "polygon"}));
  app.add_option("--resolution", o.cfg.resolution_m)->check(positive_number());
  CLI::Option* range = app.add_option("--sensor-range", o.cfg.sensor_range_m)->check(positive_number());
  CLI::Option* fov = app.add_option("--sensor-fov", o.cfg.sensor_fov_deg)->check(number_in(1e-9, 360));
  add_on_off(app, "--tracking", o.cfg.tracking, "occlusion tracking");
  app.add_option("--update-every", o.cfg.update_every)->check(whole_number(1, kMaxSteps));
  o.in.add_to(app);
  add_on_off(app, "--safety", o.safety, "the safety assessment");
  app.add_option("--rmax", o.cfg.safety.r_max)->check(number_in(0, 1e300, true));
  app.add_option("--threads", o.cfg.threads)->check(whole_number(0, std::numeric_limits<int>::max()));
  app.add_option("--cadence", o.cfg.cadence_steps)->check(whole_number(1, kMaxCadenceSteps));
  o.add_to(app);
  app.add_option("--export-commonroad", o.export_commonroad);
  app.add_option("--export-areas", o.export_areas);
  set.parse(args);
  o.check();
  if (!o.cfg.sensors.empty() && range->count() + fov->count() > 0)
    throw UsageError(
        "--sensor-range and --sensor-fov set the single default sensor; the configuration lists "
        "sensors (edit their range_m and fov_deg)");
  if (o.in.ego_obstacle && ego->count() > 0) throw UsageError("--ego and --ego-obstacle both give the ego's motion");
  if (o.in.ego_obstacle) o.ego = "obstacle";
  if (o.variant != "grid" && !(o.export_areas.empty() && o.export_commonroad.empty()))
    throw UsageError("--export-areas and --export-commonroad need the grid variant");
  if (!o.safety && !o.export_commonroad.empty()) throw UsageError("--export-commonroad needs --safety on");
  return o;
}

// Lenient reads and suspect geometry are worth knowing before the numbers.
void print_warnings(const Scenario& sc, const RoadNetwork& net) {
  std::vector<std::string> warnings = sc.warnings;
  warnings.insert(warnings.end(), net.warnings().begin(), net.warnings().end());
  for (std::size_t i = 0; i < warnings.size() && i < kMaxWarningsShown; ++i)
    std::fprintf(stderr, "warning: %s\n", warnings[i].c_str());
  if (warnings.size() > kMaxWarningsShown)
    std::fprintf(stderr, "warning: ... and %zu more (umbra validate lists them all)\n",
                 warnings.size() - kMaxWarningsShown);
}

// The safety assessment reads the grid's occluded cells: grid variant only.
std::unique_ptr<SafetyModule> make_safety(const Options& o, const Scenario& sc, const RoadNetwork& net,
                                          const OcclusionModel& model, const EgoPath& ego) {
  const auto* grid = dynamic_cast<const GridOcclusion*>(&model);
  if (!o.safety || !grid) return nullptr;
  std::unique_ptr<SafetyModule> safety;
  try {
    safety = std::make_unique<SafetyModule>(*grid, o.cfg.safety, sc.dt_s, sc.obstacles.size());
  } catch (const std::invalid_argument& e) {
    throw InputError(o.config_file.empty() ? o.scenario : o.config_file, 0, e.what());
  }
  const ReferencePath ref = ego_reference(sc, net, ego, o.ego == "route");
  safety->set_reference(ref.frame, ref.lanes);
  return safety;
}

// What one run accumulates over its steps.
struct RunTotals {
  std::vector<double> times, t_s, occ_series, memoryless_series;
  double sum_occ = 0, sum_occ_all = 0, max_risk = 0;
  int phantoms_max = 0;
  std::vector<std::pair<int, int>> sensor_inside;  // (step, obstacle index) where the sensor was inside it
  std::unique_ptr<AgentExport> agents;             // --export-commonroad
  std::unique_ptr<AreaExport> areas;               // --export-areas
};

// The steps where the ego's sensor was inside an obstacle (a replayed ego
// that overlaps it), one warning per run of consecutive steps of one obstacle.
void warn_sensor_inside(const Scenario& sc, const std::vector<std::pair<int, int>>& events) {
  for (std::size_t i = 0; i < events.size();) {
    std::size_t j = i;
    while (j + 1 < events.size() && events[j + 1].second == events[i].second &&
           events[j + 1].first == events[j].first + 1)
      ++j;
    const Obstacle& o = sc.obstacles[static_cast<std::size_t>(events[i].second)];
    std::fprintf(stderr,
                 "warning: %s: a sensor of the ego is inside obstacle %lld (%s) at steps %d-%d (t = %.1f-%.1f s): the "
                 "ego overlaps it; it occludes nothing there\n",
                 sc.file.c_str(), static_cast<long long>(o.id), to_string(o.type), events[i].first, events[j].first,
                 events[i].first * sc.dt_s, events[j].first * sc.dt_s);
    i = j + 1;
  }
}

// steps.csv under its temporary name (null without --out); renamed into
// place when the run is complete.
std::unique_ptr<OutputFile> open_steps_csv(const Options& o) {
  namespace fs = std::filesystem;
  if (o.out.empty()) return nullptr;
  make_output_dir(o.out);
  if (o.frames) make_output_dir(fs::path(o.out) / "frames");
  auto file = std::make_unique<OutputFile>(fs::path(o.out) / "steps.csv");
  std::ofstream& csv = file->stream();
  csv << "step,time_s,ego_x,ego_y,ego_orientation,ego_velocity,visible_area_m2,occluded_area_m2,"
         "occluded_area_all_m2,visible_obstacles,step_us,memoryless_occluded_area_m2,tracked_obstacles,phantoms,"
         "max_risk,safety_us\n";
  return file;
}

void write_steps_row(std::ostream& csv, const Scenario& sc, int t, const EgoState& e, const StepResult& r,
                     const SafetyModule* safety, double risk, double safety_us) {
  char line[512];
  std::snprintf(line, sizeof line, "%d,%.3f,%.4f,%.4f,%.5f,%.4f,%.3f,%.3f,%.3f,%d,%.1f,%.3f,%d,%d,%.6f,%.1f\n", t,
                t * sc.dt_s, e.position.x(), e.position.y(), e.orientation_rad, e.velocity_mps, r.visible_area_m2,
                r.occluded_area_m2, r.occluded_area_all_m2, r.visible_obstacles, r.step_us,
                r.memoryless_occluded_area_m2, safety ? safety->tracked_count() : 0,
                safety ? safety->phantom_count() : 0, risk, safety_us);
  csv << line;
}

void write_run_frame(const Options& o, const Scenario& sc, const RoadNetwork& net, const Replay& replay,
                     const EgoPath& ego, int k, double risk) {
  const int t = ego.steps[static_cast<std::size_t>(k)];
  const SafetyModule* safety = replay.safety();
  if (!safety) {
    write_step_frame(o.out, sc, net, replay.model(), ego, k, replay.result());
    return;
  }
  const auto& grid = dynamic_cast<const GridOcclusion&>(replay.model());
  render::FrameScene f = grid_frame_scene(sc, net, grid, ego, k, replay.result());
  add_safety_layers(f, *safety);
  char extra[96];
  std::snprintf(extra, sizeof extra, "  phantoms %d  tracked %d  risk %.3f", safety->phantom_count(),
                safety->tracked_count(), risk);
  f.title += extra;
  write_scene_frame(o.out, t, f);
}

void write_summary(const Options& o, int steps, const OcclusionModel& model, bool safety, const RunTotals& tot,
                   double p50, double p99, double pmax) {
  Json j;
  j["scenario"] = o.scenario;
  j["variant"] = o.variant;
  j["profile"] = o.cfg.profile;
  j["cadence_steps"] = o.cfg.cadence_steps;
  j["tracking"] = o.cfg.tracking;
  j["update_every"] = o.cfg.update_every;
  j["resolution_m"] = json_number(o.cfg.resolution_m);
  j["sensor_range_m"] = json_number(sensor_reach_m(o.cfg));  // the farthest any sensor sees from the ego
  j["sensors"] = effective_sensors(o.cfg).size();
  j["steps"] = steps;
  j["cells"] = model.cell_count();
  j["road_area_m2"] = json_number(model.road_area_m2());
  j["sum_occluded_area_m2"] = json_number(tot.sum_occ);
  j["sum_occluded_area_all_m2"] = json_number(tot.sum_occ_all);
  j["step_us_p50"] = json_number(p50);
  j["step_us_p99"] = json_number(p99);
  j["step_us_max"] = json_number(pmax);
  j["safety"] = safety;
  j["rmax"] = json_number(o.cfg.safety.r_max);
  j["max_risk"] = json_number(tot.max_risk);
  j["phantoms_max"] = tot.phantoms_max;
  write_json_file(std::filesystem::path(o.out) / "summary.json", j);
  if (o.frames)
    render::write_line_plot_png((std::filesystem::path(o.out) / "occluded_area.png").string(),
                                "Occluded area in sensor range", "time (s)", "occluded area (m2)", tot.t_s,
                                {{o.cfg.tracking ? "with tracking" : "tracking off", tot.occ_series},
                                 {"without tracking (memoryless)", tot.memoryless_series}});
}

// One step of the replay, the risk of the ego's own next horizon, the row.
void run_step(const Options& o, const EgoPath& ego, int k, Replay& replay, OutputFile* csv, RunTotals& tot,
              TrajectoryBatch& own_path, std::vector<TrajectoryRisk>& own_risk) {
  const EgoState& e = ego.states[static_cast<std::size_t>(k)];
  const int t = ego.steps[static_cast<std::size_t>(k)];
  const StepResult& r = replay.step(t, e);
  if (!replay.ran()) return;  // cadence_steps: the module runs, and the run logs, every K-th step
  const SafetyModule* safety = replay.safety();
  double safety_us = 0;
  if (safety) {
    const auto s0 = std::chrono::steady_clock::now();
    ego_path_batch(ego, k, safety->horizon_steps(), own_path);
    safety->assess(own_path, own_risk);
    safety_us =
        replay.safety_us() + std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - s0).count();
    tot.max_risk = std::max(tot.max_risk, own_risk[0].max_risk);
    tot.phantoms_max = std::max(tot.phantoms_max, safety->phantom_count());
  }
  const double risk = safety ? own_risk[0].max_risk : 0.0;
  if (r.sensor_inside >= 0) tot.sensor_inside.emplace_back(t, r.sensor_inside);
  if (tot.agents && safety) tot.agents->add_step(t, *safety);
  if (tot.areas) tot.areas->add_step(t, t * replay.scenario().dt_s, dynamic_cast<const GridOcclusion&>(replay.model()));
  tot.times.push_back(r.step_us);
  tot.t_s.push_back(t * replay.scenario().dt_s);
  tot.occ_series.push_back(r.occluded_area_m2);
  tot.memoryless_series.push_back(r.memoryless_occluded_area_m2);
  tot.sum_occ += r.occluded_area_m2;
  tot.sum_occ_all += r.occluded_area_all_m2;
  if (csv) write_steps_row(csv->stream(), replay.scenario(), t, e, r, safety, risk, safety_us);
  if (o.frames) write_run_frame(o, replay.scenario(), replay.model().network(), replay, ego, k, risk);
}

void write_exports(const Options& o, const RunTotals& tot) {
  if (tot.agents) {
    tot.agents->write(o.scenario, o.export_commonroad);
    std::printf("wrote %s: %zu phantoms, %zu tracked obstacles\n", o.export_commonroad.c_str(), tot.agents->phantoms(),
                tot.agents->tracked());
  }
  if (tot.areas) {
    tot.areas->write(o.export_areas);
    std::printf("wrote %s\n", o.export_areas.c_str());
  }
}

}  // namespace

int cmd_run(const Args& args) {
  Options o;
  const std::string help = with_input_help(kRunHelp);
  if (const auto stop = parse_or_exit([&] { o = parse(args); }, help.c_str())) return *stop;
  if (!o.video.empty() && !ffmpeg_available()) throw InputError(o.video, 0, kNeedsFfmpeg);  // before the run, not after
  Inputs inputs = load_inputs(o.scenario, o.in, o.cfg);
  const Scenario& sc = inputs.scenario;
  const RoadNetwork net(sc);
  print_warnings(sc, net);
  std::unique_ptr<OcclusionModel> model = make_model(o.variant, net, o.cfg, sc.dt_s, o.scenario);
  if (!inputs.static_segments.empty()) model->set_static_segments(inputs.static_segments);
  const EgoPath ego = inputs.ego_path    ? *inputs.ego_path
                      : o.ego == "route" ? ego_along_route(sc, net)
                                         : read_ego_csv(o.ego);
  int steps = static_cast<int>(ego.states.size());
  if (o.steps >= 0) steps = std::min(steps, o.steps);
  std::unique_ptr<SafetyModule> safety = make_safety(o, sc, net, *model, ego);
  Replay replay(sc, *model, safety.get());
  TrajectoryBatch own_path;
  std::vector<TrajectoryRisk> own_risk(1);
  const std::unique_ptr<OutputFile> csv = open_steps_csv(o);
  RunTotals tot;
  if (!o.export_commonroad.empty()) tot.agents = std::make_unique<AgentExport>();
  if (!o.export_areas.empty()) tot.areas = std::make_unique<AreaExport>();
  const bool tty = isatty(STDERR_FILENO);
  for (int k = 0; k < steps; ++k) {
    run_step(o, ego, k, replay, csv.get(), tot, own_path, own_risk);
    if (tty)
      std::fprintf(stderr, "\r[%-40s] %d/%d", std::string(static_cast<std::size_t>(40 * (k + 1) / steps), '#').c_str(),
                   k + 1, steps);
  }
  if (tty) std::fprintf(stderr, "\n");
  warn_sensor_inside(sc, tot.sensor_inside);
  const double p50 = percentile(tot.times, 0.5), p99 = percentile(tot.times, 0.99),
               pmax = tot.times.empty() ? 0 : *std::max_element(tot.times.begin(), tot.times.end());
  std::printf(
      "%s: %s variant, %d steps, %zu lanelets, %zu cells at %.3g m; summed occluded area %.1f m2 in range "
      "(%.1f m2 on the road); step p50 %.0f us, p99 %.0f us, max %.0f us\n",
      o.scenario.c_str(), o.variant.c_str(), steps, net.size(), model->cell_count(), o.cfg.resolution_m, tot.sum_occ,
      tot.sum_occ_all, p50, p99, pmax);
  write_exports(o, tot);
  if (csv) {
    csv->commit();
    write_summary(o, steps, *model, safety != nullptr, tot, p50, p99, pmax);
    std::printf("wrote %s/steps.csv and summary.json%s\n", o.out.c_str(),
                o.frames ? ", frames/ and occluded_area.png" : "");
    write_report_and_video(o.out, o.report, o.video);
  }
  return 0;
}

int cmd_config(const Args& args) {
  bool parity = false;
  EngineConfig cfg;
  const auto stop = parse_or_exit(
      [&] {
        OptionSet set("config");
        set.add_profile_and_config(cfg);
        set.app().add_flag("--parity", parity);
        set.parse(args);
      },
      "usage: umbra config [--profile paper|strict] [--config FILE.yaml] [--parity]\n"
      "Prints every engine parameter with its default (the profile's, or the file's value) and unit, as YAML.\n"
      "--parity prints instead a Markdown table of the parameters where the two profiles differ.\n");
  if (stop) return *stop;
  if (parity) {
    std::fputs(profiles_markdown().c_str(), stdout);
    return 0;
  }
  std::fputs(config_to_yaml(cfg).c_str(), stdout);
  return 0;
}

}  // namespace umbra::cli
