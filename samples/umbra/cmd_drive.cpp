// umbra drive SCENARIO: the closed loop (Frenet planner + occlusion module),
// and umbra reproduce: the paper's T-junction experiments in one command.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "commands.hpp"
#include "exports.hpp"
#include "frames.hpp"
#include "html_report.hpp"
#include "inputs.hpp"
#include "options.hpp"
#include "output_file.hpp"
#include "report.hpp"
#include "umbra/closed_loop.hpp"
#include "umbra/commonroad.hpp"
#include "umbra/config_yaml.hpp"
#include "umbra/error.hpp"
#include "video.hpp"

namespace umbra::cli {
namespace {

const char* kDriveHelp =
    "usage: umbra drive [SCENARIO] [options]\n"
    "\n"
    "Drives the planning problem's ego with a sampling-based Frenet planner. Every\n"
    "step the occlusion module rates the candidates in cost order and the first one\n"
    "whose risk passes R_max is driven. Without SCENARIO: the bundled T-junction.\n"
    "\n"
    "options:\n"
    "  --mode M               ours (tracking, phantoms, risk; default), notrack\n"
    "                         (phantoms from the memoryless occlusion), baseline (no\n"
    "                         occlusion module), omniscient (sees everything, no phantoms),\n"
    "                         frenetix-occlusion (the predecessor: phantoms, no tracking\n"
    "                         of areas or of obstacles out of sight)\n"
    "  --rmax R               risk threshold R_max (default 0.10; inf: no threshold)\n"
    "  --add-agent SPEC       TYPE,x,y,velocity,step[,orientation]: an agent that appears\n"
    "                         at that step and follows the lanelet it stands on\n"
    "                         (repeatable), e.g. bicycle,16.2,9.5,5.5,15\n"
    "%s"  // InputOptions::help
    "  --steps N              at most N steps\n"
    "  --replan-every K       replanning interval in steps (default 1)\n"
    "  --prediction P         how visible road users are predicted: lanes (default: along\n"
    "                         their lanelet and each successor branch) or straight\n"
    "                         (constant velocity, the paper's comparison)\n"
    "  --desired-speed V      desired speed (m/s; default: the goal's velocity interval,\n"
    "                         else the lanelet's speed limit, else 50 km/h)\n"
    "  --goal-weight W        cost per squared second a candidate would enter the goal\n"
    "                         region late (default 1000; 0: none, as the reference)\n"
    "  --resolution M         cell size (m, default 0.25)\n"
    "  --threads N            worker threads (default: all cores)\n"
    "  --config FILE.yaml     every engine and safety parameter (see umbra config)\n"
    "  --profile P            paper (default: the reference's semantics) or strict\n"
    "                         (umbra's stricter choices; umbra config --parity lists them)\n"
    "  --cadence K            the whole module (and replanning) every K steps (default 1)\n"
    "  --out DIR              write DIR/steps.csv and DIR/summary.json\n"
    "  --frames               also DIR/frames/step_NNNN.png with the chosen trajectory\n"
    "                         and the rejected candidates\n"
    "  --report               also write DIR/report.html (umbra report DIR; implies --frames)\n"
    "  --video FILE.mp4       also encode the frames with ffmpeg (implies --frames)\n"
    "  --solution FILE.xml    the driven trajectory as a CommonRoad solution (ksTrajectory)\n"
    "  Options take --name value or --name=value.\n"
    "  -h, --help             this help\n";

const char* kReproduceHelp =
    "usage: umbra reproduce [SCENARIO] [--out DIR] [--steps N] [--profile P] [--config FILE] [--add-agent SPEC]\n"
    "                       [--prediction P]\n"
    "\n"
    "The paper's T-junction experiments (default scenario: the shared\n"
    "OcclusionAwareMotionPlanning/T-Junction-left-turn.xml when present, else the bundled\n"
    "one) with the hidden cyclist bicycle,16.2,9.5,5.5,15: the modes ours, baseline,\n"
    "omniscient, frenetix-occlusion and notrack, and the R_max sweep 0.05, 0.10, 0.20, inf\n"
    "for ours; each with the module every step and every 3rd step (the published code).\n"
    "Writes DIR/modes.csv, DIR/rmax.csv, DIR/modes_k3.csv, DIR/rmax_k3.csv, the plots\n"
    "DIR/modes_velocity.png, DIR/modes_risk.png, DIR/rmax_velocity.png, DIR/rmax_risk.png\n"
    "(and _k3) over s, and each run's steps.csv and summary.json under DIR/<run>/.\n"
    "--profile P (paper, the default, or strict) and --config FILE as for drive;\n"
    "--prediction P as for drive, here by default straight (the paper's comparison).\n"
    "--add-agent SPEC replaces the hidden cyclist (default: the paper's on its T-junction;\n"
    "on the bundled scenario bicycle,-1.75,14,5.5,35,-1.5708: hidden by its truck, riding\n"
    "south on the side road into the ego's left turn).\n";

struct Cli : OutputOptions {
  std::string scenario = UMBRA_DEFAULT_SCENARIO;
  DriveOptions d;
  InputOptions in;
  std::string solution;
};

// --prediction lanes|straight into `p`.
void add_prediction_option(CLI::App& app, LanePredictionConfig& p) {
  app.add_option_function<std::string>("--prediction", [&p](const std::string& v) { p.follow_lanes = v == "lanes"; })
      ->check(CLI::IsMember({"lanes", "straight"}));
}

Cli parse(const Args& args) {
  Cli c;
  OptionSet set("drive");
  CLI::App& app = set.app();
  set.add_profile_and_config(c.d.cfg);  // first: the other options override them
  std::vector<std::string> agents;
  app.add_option("scenario", c.scenario);
  app.add_option_function<std::string>("--mode", [&c](const std::string& m) { c.d.mode = parse_mode(m); });
  app.add_option("--rmax", c.d.cfg.safety.r_max)->check(number_in(0, 1e300, true));
  app.add_option("--add-agent", agents)->allow_extra_args(false);
  c.in.add_to(app);
  app.add_option("--steps", c.d.steps)->check(whole_number(0, kMaxSteps));
  app.add_option("--replan-every", c.d.replan_every)->check(whole_number(1, kMaxSteps));
  app.add_option("--desired-speed", c.d.planner.desired_speed_mps)->check(positive_number());
  app.add_option("--goal-weight", c.d.planner.w_goal_late)->check(number_in(0, 1e300));
  add_prediction_option(app, c.d.prediction);
  app.add_option("--resolution", c.d.cfg.resolution_m)->check(positive_number());
  app.add_option("--threads", c.d.cfg.threads)->check(whole_number(0, std::numeric_limits<int>::max()));
  app.add_option("--cadence", c.d.cfg.cadence_steps)->check(whole_number(1, kMaxCadenceSteps));
  c.add_to(app);
  app.add_option("--solution", c.solution);
  set.parse(args);
  for (const std::string& a : agents) c.d.agents.push_back(parse_added_agent(a));
  c.check();
  return c;
}

// steps.csv's collision_kind: 0 none, 1 ego_fault, 2 struck (numeric, as
// every column of steps.csv; summary.json names the outcome).
int collision_kind(const DriveStep& s, const DriveResult& r) {
  if (!s.collision) return 0;
  return r.outcome == DriveOutcome::Struck ? 2 : 1;
}

void write_outputs(const std::string& out, const std::string& scenario, const DriveOptions& d, const DriveResult& r) {
  namespace fs = std::filesystem;
  make_output_dir(out);
  OutputFile csv_file(fs::path(out) / "steps.csv");
  std::ofstream& csv = csv_file.stream();
  csv << "step,time_s,s_m,ego_x,ego_y,ego_orientation,ego_velocity,ego_acceleration,max_risk,phantoms,tracked,"
         "collision,"
         "candidates,feasible,fallback,step_us,module_ran,collision_kind\n";
  std::vector<double> us;
  for (const DriveStep& s : r.steps) {
    char line[400];
    std::snprintf(line, sizeof line, "%d,%.3f,%.3f,%.4f,%.4f,%.5f,%.4f,%.4f,%.6f,%d,%d,%d,%d,%d,%d,%.1f,%d,%d\n",
                  s.step, s.time_s, s.s_m, s.x, s.y, s.orientation_rad, s.velocity_mps, s.acceleration_mps2, s.max_risk,
                  s.phantoms, s.tracked, s.collision ? 1 : 0, s.candidates, s.feasible, s.fallback ? 1 : 0, s.step_us,
                  s.module_ran ? 1 : 0, collision_kind(s, r));
    csv << line;
    if (s.module_ran) us.push_back(s.step_us);  // planning cycles only (cadence_steps)
  }
  csv_file.commit();
  Json j;
  j["scenario"] = scenario;
  j["mode"] = to_string(d.mode);
  j["profile"] = d.cfg.profile;
  j["cadence_steps"] = d.cfg.cadence_steps;
  j["rmax"] = json_number(d.cfg.safety.r_max);
  j["steps"] = r.steps.size();
  j["collision"] = r.collision;
  j["collision_step"] = r.collision_step;
  j["min_velocity"] = json_number(r.min_velocity_mps);
  j["goal_reached"] = r.goal_reached;
  j["outcome"] = to_string(r.outcome);
  j["collision_obstacle"] = r.collision_obstacle;
  j["time_to_goal_s"] = json_number(r.time_to_goal_s);
  j["ego_obstacle"] = r.ego_obstacle;
  j["warnings"] = r.warnings;
  j["step_us_p50"] = json_number(percentile(us, 0.5));
  j["step_us_p99"] = json_number(percentile(us, 0.99));
  j["agents_visible_step"] = r.agent_visible_step;
  Json s_m = Json::array();
  for (double v : r.agent_visible_s_m) s_m.push_back(json_number(v));
  j["agents_visible_s_m"] = s_m;
  write_json_file(fs::path(out) / "summary.json", j);
}

void print_summary(const std::string& scenario, const DriveOptions& d, const DriveResult& r) {
  std::vector<double> us;
  for (const DriveStep& s : r.steps)
    if (s.module_ran) us.push_back(s.step_us);
  for (const std::string& w : r.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  const std::string hit = "COLLISION (" + std::string(to_string(r.outcome)) + ") with obstacle " +
                          std::to_string(r.collision_obstacle) + " at step " + std::to_string(r.collision_step);
  std::printf("%s: mode %s, R_max %g, %zu steps, %s, min velocity %.2f m/s, goal %s, step p50 %.0f us, p99 %.0f us",
              scenario.c_str(), to_string(d.mode), d.cfg.safety.r_max, r.steps.size(),
              r.collision ? hit.c_str() : "no collision", r.min_velocity_mps,
              r.goal_reached ? "reached" : "not reached", percentile(us, 0.5), percentile(us, 0.99));
  for (std::size_t i = 0; i < r.agent_visible_step.size(); ++i)
    std::printf("; agent %zu visible at step %d (s = %.1f m)", i + 1, r.agent_visible_step[i], r.agent_visible_s_m[i]);
  std::printf("\n");
}

// A drive frame: the grid, the agents, the candidates the planner rejected
// (grey), those the risk check rejected (red) and the chosen trajectory.
void write_drive_frame(const std::string& out, const DriveView& v) {
  EgoPath ego;
  ego.steps = {v.step.step};
  ego.states = {EgoState{Vec2(v.step.x, v.step.y), v.step.orientation_rad, v.step.velocity_mps}};
  ego.route = v.route;
  StepResult sr;  // the frame's title numbers come from the engine's cells
  render::FrameScene f = grid_frame_scene(v.sc, v.net, v.eng, ego, 0, sr);
  if (v.safety) add_safety_layers(f, *v.safety);
  const TrajectoryBatch& rj = v.planner.rejected();
  for (int i = 0; i < rj.count; ++i) {
    std::vector<Vec2> p;
    for (int t = 0; t < rj.steps; ++t)
      p.emplace_back(rj.x[static_cast<std::size_t>(i) * rj.steps + t],
                     rj.y[static_cast<std::size_t>(i) * rj.steps + t]);
    f.rejected_paths.push_back(std::move(p));
  }
  const TrajectoryBatch& fb = v.planner.feasible();
  for (int i = 0; i < v.chosen_index && i < fb.count; ++i) {
    std::vector<Vec2> p;
    for (int t = 0; t < fb.steps; ++t)
      p.emplace_back(fb.x[static_cast<std::size_t>(i) * fb.steps + t],
                     fb.y[static_cast<std::size_t>(i) * fb.steps + t]);
    f.risky_paths.push_back(std::move(p));
  }
  for (int t = 0; t < v.chosen.steps; ++t)
    f.chosen_path.emplace_back(v.chosen.x[static_cast<std::size_t>(t)], v.chosen.y[static_cast<std::size_t>(t)]);
  char title[200];
  std::snprintf(title, sizeof title, "%s  step %d  t=%.1f s  v=%.1f m/s  risk %.3f  phantoms %d  feasible %d/%d%s%s",
                to_string(v.mode), v.step.step, v.step.time_s, v.step.velocity_mps, v.step.max_risk, v.step.phantoms,
                v.step.feasible, v.step.candidates, v.step.fallback ? "  FALLBACK" : "",
                v.step.collision ? "  COLLISION" : "");
  f.title = title;
  write_scene_frame(out, v.step.step, f);
}

DriveResult run_one(const Scenario& sc, const DriveOptions& d, const std::string& out, bool frames) {
  std::function<void(const DriveView&)> on_step;
  if (frames) {
    make_output_dir(std::filesystem::path(out) / "frames");  // a clear error (exit 2), not a filesystem_error
    on_step = [&](const DriveView& v) { write_drive_frame(out, v); };
  }
  return drive(sc, d, on_step);
}

// One run of the reproduction: its name, options and result.
struct Run {
  std::string name;
  DriveOptions d;
  DriveResult r;
};

// Drives each run and writes its folder and a table row.
void run_table(const std::string& scenario, std::vector<Run>& runs, const std::string& out, const std::string& file) {
  namespace fs = std::filesystem;
  OutputFile csv_file(fs::path(out) / file);
  std::ofstream& csv = csv_file.stream();
  csv << "run,mode,profile,cadence_steps,rmax,steps,collision,collision_step,min_velocity,goal_reached,"
         "cyclist_visible_step,cyclist_visible_s_m,max_risk\n";
  const Scenario sc = read_commonroad_file(scenario);
  for (Run& run : runs) {
    run.r = drive(sc, run.d);
    write_outputs((fs::path(out) / run.name).string(), scenario, run.d, run.r);
    print_summary(scenario, run.d, run.r);
    double max_risk = 0;
    for (const DriveStep& s : run.r.steps) max_risk = std::max(max_risk, s.max_risk);
    csv << csv_field(run.name) << "," << to_string(run.d.mode) << "," << csv_field(run.d.cfg.profile) << ","
        << run.d.cfg.cadence_steps << "," << run.d.cfg.safety.r_max << "," << run.r.steps.size() << ","
        << run.r.collision << "," << run.r.collision_step << "," << run.r.min_velocity_mps << "," << run.r.goal_reached
        << "," << run.r.agent_visible_step[0] << "," << run.r.agent_visible_s_m[0] << "," << max_risk << "\n";
  }
  csv_file.commit();
}

// A run's velocity or risk resampled onto the grid x (+ s0); NaN where it has no data.
std::vector<double> series_over_s(const Run& r, const std::vector<double>& x, double s0, bool risk) {
  std::vector<double> y(x.size(), std::numeric_limits<double>::quiet_NaN());
  const auto& st = r.r.steps;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double s = x[i] + s0;
    for (std::size_t k = 0; k + 1 < st.size(); ++k)
      if (st[k].s_m <= s && s <= st[k + 1].s_m && st[k + 1].s_m > st[k].s_m) {
        const double f = (s - st[k].s_m) / (st[k + 1].s_m - st[k].s_m);
        const double a = risk ? st[k].max_risk : st[k].velocity_mps;
        const double b = risk ? st[k + 1].max_risk : st[k + 1].velocity_mps;
        y[i] = a + f * (b - a);
        break;
      }
  }
  return y;
}

// Velocity and risk over s of every run, on one s grid.
void plots_over_s(const std::vector<Run>& runs, const std::string& out, const std::string& stem,
                  const std::string& what) {
  namespace fs = std::filesystem;
  double s0 = 1e300, s1 = -1e300;
  for (const Run& r : runs)
    for (const DriveStep& s : r.r.steps) {
      s0 = std::min(s0, s.s_m);
      s1 = std::max(s1, s.s_m);
    }
  if (!(s1 > s0)) return;
  constexpr double kGridM = 0.5;
  std::vector<double> x;
  for (double s = s0; s <= s1 + 1e-9; s += kGridM) x.push_back(s - s0);
  std::vector<render::Series> v, rk;
  for (const Run& r : runs) {
    v.push_back({r.name, series_over_s(r, x, s0, false)});
    rk.push_back({r.name, series_over_s(r, x, s0, true)});
  }
  const double vis = runs.front().r.agent_visible_s_m[0] - s0;
  char t[160];
  std::snprintf(t, sizeof t, "%s: velocity over s (cyclist visible to ours at s = %.1f m)", what.c_str(), vis);
  render::write_line_plot_png((fs::path(out) / (stem + "_velocity.png")).string(), t, "s along the path (m)",
                              "velocity (m/s)", x, v);
  std::snprintf(t, sizeof t, "%s: risk of the driven trajectory over s", what.c_str());
  render::write_line_plot_png((fs::path(out) / (stem + "_risk.png")).string(), t, "s along the path (m)", "max risk", x,
                              rk);
}

// The modes and the R_max sweep at one cadence, each with the paper's hidden
// cyclist, from configuration `base`.
void reproduction_runs(int steps, const EngineConfig& base, const LanePredictionConfig& pred, const AddedAgent& cyclist,
                       std::vector<Run>& modes, std::vector<Run>& sweep) {
  for (DriveMode m : {DriveMode::Ours, DriveMode::Baseline, DriveMode::Omniscient, DriveMode::FrenetixOcclusion,
                      DriveMode::NoTrack}) {
    Run run;
    run.name = to_string(m);
    run.d.mode = m;
    run.d.steps = steps;
    run.d.agents = {cyclist};
    run.d.cfg = base;
    run.d.prediction = pred;
    modes.push_back(run);
  }
  for (double r : {0.05, 0.10, 0.20, std::numeric_limits<double>::infinity()}) {
    Run run;
    char name[32];
    std::snprintf(name, sizeof name, std::isinf(r) ? "rmax_inf" : "rmax_%.2f", r);
    run.name = name;
    run.d.steps = steps;
    run.d.agents = {cyclist};
    run.d.cfg = base;
    run.d.prediction = pred;
    run.d.cfg.safety.r_max = r;
    sweep.push_back(run);
  }
}

// The reproduction at one cadence: tables, each run's folder and the plots,
// under `out` (file names end in `suffix`).
void reproduce_at(const std::string& scenario, int steps, EngineConfig base, const LanePredictionConfig& pred,
                  const AddedAgent& cyclist, int cadence, const std::string& out, const std::string& suffix) {
  base.cadence_steps = cadence;
  std::vector<Run> modes, sweep;
  reproduction_runs(steps, base, pred, cyclist, modes, sweep);
  for (Run& r : modes) r.name += suffix;
  for (Run& r : sweep) r.name += suffix;
  run_table(scenario, modes, out, "modes" + suffix + ".csv");
  run_table(scenario, sweep, out, "rmax" + suffix + ".csv");
  const std::string every = cadence == 1 ? "every step" : "every " + std::to_string(cadence) + " steps";
  plots_over_s(modes, out, "modes" + suffix, "Modes, module " + every);
  plots_over_s(sweep, out, "rmax" + suffix, "R_max sweep (ours), module " + every);
}

}  // namespace

int cmd_drive(const Args& args) {
  Cli c;
  const std::string help = with_input_help(kDriveHelp);
  if (const auto stop = parse_or_exit([&] { c = parse(args); }, help.c_str())) return *stop;
  if (!c.video.empty() && !ffmpeg_available()) throw InputError(c.video, 0, kNeedsFfmpeg);  // before the run
  Inputs inputs = load_inputs(c.scenario, c.in, c.d.cfg);
  c.d.static_segments = std::move(inputs.static_segments);
  DriveResult r;
  try {
    r = run_one(inputs.scenario, c.d, c.out, c.frames);
  } catch (const AgentPlacementError& e) {
    print_error(e.what());
    return 1;
  }
  print_summary(c.scenario, c.d, r);
  if (!c.out.empty()) {
    write_outputs(c.out, c.scenario, c.d, r);
    std::printf("wrote %s/steps.csv and summary.json%s\n", c.out.c_str(), c.frames ? " and frames/" : "");
    write_report_and_video(c.out, c.report, c.video);
  }
  if (!c.solution.empty()) {
    double planning_us = 0;
    for (const DriveStep& s : r.steps) planning_us += s.step_us;
    write_solution(c.solution, inputs.scenario, r, planning_us * 1e-6);
    std::printf("wrote %s (a CommonRoad solution, %zu states)\n", c.solution.c_str(), r.steps.size());
  }
  return 0;
}

// The hidden cyclist of the reproduction: the paper's on its T-junction; on
// the bundled one the same role by that scenario's geometry (hidden by its
// truck on the side road's southbound lane, riding south into the ego's left
// turn); on any other scenario --add-agent gives it.
std::string default_cyclist(const std::string& scenario) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::equivalent(scenario, UMBRA_DEFAULT_SCENARIO, ec)) return "bicycle,-1.75,14,5.5,35,-1.5707963267948966";
  return "bicycle,16.2,9.5,5.5,15";
}

int cmd_reproduce(const Args& args) {
  std::string scenario, out = "out/reproduce", cyclist;
  int steps = -1;
  EngineConfig base;
  LanePredictionConfig pred;
  pred.follow_lanes = false;  // the paper's comparison: straight lines
  const auto stop = parse_or_exit(
      [&] {
        OptionSet set("reproduce");
        CLI::App& app = set.app();
        set.add_profile_and_config(base);
        app.add_option("scenario", scenario);
        app.add_option("--out", out);
        app.add_option("--steps", steps)->check(whole_number(0, kMaxSteps));
        app.add_option("--add-agent", cyclist);
        add_prediction_option(app, pred);
        set.parse(args);
      },
      kReproduceHelp);
  if (stop) return *stop;
  if (scenario.empty()) {
    const std::string shared =
        std::string(UMBRA_SHARED_DIR) + "/scenarios/OcclusionAwareMotionPlanning/T-Junction-left-turn.xml";
    scenario = std::filesystem::exists(shared) ? shared : UMBRA_DEFAULT_SCENARIO;
  }
  AddedAgent agent;
  if (const auto stop2 = parse_or_exit(
          [&] { agent = parse_added_agent(cyclist.empty() ? default_cyclist(scenario) : cyclist); }, kReproduceHelp))
    return *stop2;
  make_output_dir(out);
  // Every step (the default, 0.1 s) and every 3rd step (the published code).
  try {
    reproduce_at(scenario, steps, base, pred, agent, 1, out, "");
    reproduce_at(scenario, steps, base, pred, agent, 3, out, "_k3");
  } catch (const AgentPlacementError& e) {
    print_error(std::string(e.what()) + " (give the hidden road user with --add-agent)");
    return 1;
  }
  std::printf("wrote %s/modes.csv, rmax.csv, modes_k3.csv, rmax_k3.csv and the plots\n", out.c_str());
  return 0;
}

}  // namespace umbra::cli
