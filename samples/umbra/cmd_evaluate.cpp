// umbra evaluate DIR_OR_FILES...: the closed loop over a whole scenario set,
// one scenario per worker, in every mode asked for; a table of outcomes, a
// summary per mode and, with --plots, their charts.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <thread>

#include "commands.hpp"
#include "options.hpp"
#include "output_file.hpp"
#include "render.hpp"
#include "report.hpp"
#include "umbra/closed_loop.hpp"
#include "umbra/error.hpp"
#include "umbra/evaluate_file.hpp"

namespace umbra::cli {
namespace {

const char* kEvaluateHelp =
    "usage: umbra evaluate DIR_OR_FILE... [options]\n"
    "\n"
    "Drives every scenario with a planning problem (directories are searched\n"
    "recursively for *.xml, in sorted order; files without a planning problem "
    "and\n"
    "copies of a file already listed are skipped and listed) in each mode, "
    "one\n"
    "scenario per worker. A file that cannot be read or driven is reported as\n"
    "outcome `refused` with the reason; the others are still evaluated. "
    "Results do\n"
    "not depend on --jobs. Files are compared in chunks and the reader "
    "refuses\n"
    "files beyond its size limit (256 MiB), so memory stays bounded.\n"
    "Exit 0 when the table is written (refused files included), 2 when an "
    "input\n"
    "does not exist or an output cannot be written (nothing that looks "
    "complete\n"
    "is left: files are renamed into place when fully written).\n"
    "\n"
    "options:\n"
    "  --mode M               ours (default), notrack, baseline, omniscient,\n"
    "                         frenetix-occlusion; repeatable or a comma list\n"
    "  --profile P            paper (default) or strict\n"
    "  --config FILE.yaml     every engine and safety parameter (see umbra "
    "config)\n"
    "  --jobs N               scenarios at a time (default: all cores; each "
    "drive then\n"
    "                         uses one thread)\n"
    "  --steps N              at most N steps per drive\n"
    "  --out DIR              output folder (default out/evaluate): "
    "evaluate.csv,\n"
    "                         summary.json\n"
    "  --plots                also DIR/success_rate.png and DIR/latency.png\n"
    "  --goal-weight W        the planner's cost per squared second of entering the goal\n"
    "                         region late (default 1000; 0: none, as the reference)\n"
    "  -h, --help             this help\n";

struct Cli {
  std::vector<std::string> inputs;
  std::vector<DriveMode> modes;
  EngineConfig cfg;
  int jobs = 0, steps = -1;
  std::string out = "out/evaluate";
  bool plots = false;
  double goal_weight = PlannerConfig{}.w_goal_late;
};

Cli parse(const Args& args) {
  Cli c;
  OptionSet set("evaluate");
  CLI::App& app = set.app();
  set.add_profile_and_config(c.cfg);
  std::vector<std::string> modes;
  app.add_option("inputs", c.inputs)->required();
  app.add_option("--mode", modes)->delimiter(',')->allow_extra_args(false);
  app.add_option("--jobs", c.jobs)->check(whole_number(0, 1024));
  app.add_option("--steps", c.steps)->check(whole_number(0, kMaxSteps));
  app.add_option("--out", c.out);
  app.add_flag("--plots", c.plots);
  app.add_option("--goal-weight", c.goal_weight)->check(number_in(0, 1e300));
  set.parse(args);
  for (const std::string& m : modes) {
    const DriveMode dm = parse_mode(m);
    if (std::find(c.modes.begin(), c.modes.end(), dm) == c.modes.end()) c.modes.push_back(dm);
  }
  if (c.modes.empty()) c.modes.push_back(DriveMode::Ours);
  return c;
}

// One scenario's job: the library's evaluation (umbra/evaluate.hpp) of its
// file.
using Job = ScenarioEvaluation;

EvaluationOptions evaluation_options(const Cli& c, int threads) {
  EvaluationOptions o;
  o.modes = c.modes;
  o.steps = c.steps;
  o.cfg = c.cfg;
  o.cfg.threads = threads;
  o.planner.w_goal_late = c.goal_weight;
  return o;
}

// A job: read the file (skipped without a planning problem), then one drive per
// mode.
void run_job(Job& j, const EvaluationOptions& o) {
  if (!j.skipped.empty()) return;
  j = evaluate_scenario_file(j.file, o);
}

// "[#####.....] done/total" on stderr, redrawn in place.
void draw_progress(std::size_t done, std::size_t total) {
  constexpr int kBarWidth = 40;
  const int filled = total ? static_cast<int>(kBarWidth * done / total) : kBarWidth;
  std::fprintf(stderr, "\r[%s%s] %zu/%zu", std::string(static_cast<std::size_t>(filled), '#').c_str(),
               std::string(static_cast<std::size_t>(kBarWidth - filled), '.').c_str(), done, total);
  if (done == total) std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

// The jobs on `workers` threads, each taking the next job index; every job
// writes only its own slot, so the results do not depend on the order.
void run_jobs(std::vector<Job>& jobs, const Cli& c, int workers) {
  const EvaluationOptions o = evaluation_options(c, workers > 1 ? 1 : c.cfg.threads);
  const bool bar = isatty(STDERR_FILENO) != 0;
  std::atomic<std::size_t> next{0}, done{0};
  std::mutex print;
  auto work = [&] {
    for (std::size_t i = next++; i < jobs.size(); i = next++) {
      run_job(jobs[i], o);
      const std::size_t n = ++done;
      if (bar) {
        const std::lock_guard<std::mutex> lock(print);
        draw_progress(n, jobs.size());
      }
    }
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < workers; ++w) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
}

void write_csv(const std::filesystem::path& path, const std::vector<Job>& jobs) {
  OutputFile f(path);
  std::ofstream& csv = f.stream();
  csv << evaluation_csv_header() << "\n";
  for (const Job& j : jobs)
    for (const EvaluationRow& r : j.rows) csv << evaluation_csv_row(r) << "\n";
  f.commit();
}

// Each file refused (unreadable, broken, too large, not drivable) once, with
// the reader's or the drive's reason: the file, the place and what is wrong.
void print_refused(const std::vector<Job>& jobs) {
  for (const Job& j : jobs) {
    std::string last;
    for (const EvaluationRow& r : j.rows)
      if (r.outcome == "refused" && r.reason != last) {
        std::printf("refused %s (%s): %s\n", j.file.c_str(), r.mode.c_str(), r.reason.c_str());
        last = r.reason;
      }
  }
}

constexpr const char* kOutcomes[] = {"goal", "ego_fault", "struck", "timeout", "refused"};

// Per mode: the count of each outcome and the success rate (goal / drives).
Json summary(const Cli& c, const std::vector<Job>& jobs) {
  Json j;
  j["profile"] = c.cfg.profile;
  Json modes = Json::object();
  for (DriveMode m : c.modes) {
    Json counts = Json::object();
    for (const char* o : kOutcomes) counts[o] = 0;
    int n = 0;
    for (const Job& job : jobs)
      for (const EvaluationRow& r : job.rows)
        if (r.mode == to_string(m)) {
          counts[r.outcome] = counts[r.outcome].get<int>() + 1;
          ++n;
        }
    Json mj;
    mj["scenarios"] = n;
    mj["outcomes"] = counts;
    mj["success_rate"] = json_number(n ? counts["goal"].get<int>() / static_cast<double>(n) : 0.0);
    modes[to_string(m)] = mj;
  }
  j["modes"] = modes;
  Json skipped = Json::array();
  for (const Job& job : jobs)
    if (!job.skipped.empty()) skipped.push_back(Json{{"file", job.file}, {"reason", job.skipped}});
  j["skipped"] = skipped;
  return j;
}

// success_rate.png (one bar per mode) and latency.png (the planning cycles'
// times of every drive, a histogram).
void write_plots(const std::filesystem::path& out, const Cli& c, const Json& sum, const std::vector<Job>& jobs) {
  std::vector<double> x, y;
  std::vector<std::string> labels;
  for (std::size_t i = 0; i < c.modes.size(); ++i) {
    const double rate = sum["modes"][to_string(c.modes[i])]["success_rate"].get<double>();
    x.push_back(static_cast<double>(i));
    y.push_back(100 * rate);
    char l[64];
    std::snprintf(l, sizeof l, "%s %.0f%%", to_string(c.modes[i]), 100 * rate);
    labels.push_back(l);
  }
  render::write_bar_chart_png((out / "success_rate.png").string(), "Goal reached without collision",
                              "mode (in --mode order)", "success rate (%)", x, y, 0.6, labels);
  std::vector<double> us;
  for (const Job& j : jobs) us.insert(us.end(), j.cycle_us.begin(), j.cycle_us.end());
  constexpr int kBins = 40;
  const double top = us.empty() ? 1.0 : std::max(1.0, percentile(us, 0.999));
  const double w = top / kBins;
  std::vector<double> bx(kBins), by(kBins, 0.0);
  for (int b = 0; b < kBins; ++b) bx[static_cast<std::size_t>(b)] = (b + 0.5) * w / 1000.0;
  for (double v : us) by[static_cast<std::size_t>(std::min(kBins - 1, static_cast<int>(v / w)))] += 1;
  render::write_bar_chart_png((out / "latency.png").string(), "Planning cycle time (all drives; last bin: slower)",
                              "cycle time (ms)", "cycles", bx, by, w / 1000.0);
}

}  // namespace

int cmd_evaluate(const Args& args) {
  Cli c;
  if (const auto stop = parse_or_exit([&] { c = parse(args); }, kEvaluateHelp)) return *stop;
  std::vector<Job> jobs;
  const std::vector<std::string> files = collect_scenario_files(c.inputs);
  const std::vector<std::string> copies = skipped_copies(files);
  for (std::size_t i = 0; i < files.size(); ++i) jobs.push_back(Job{files[i], copies[i], {}, {}});
  namespace fs = std::filesystem;
  make_output_dir(c.out);  // before the drives: an unusable --out fails at once
  const int hw = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int workers = std::clamp(c.jobs > 0 ? c.jobs : hw, 1, std::max(1, static_cast<int>(jobs.size())));
  run_jobs(jobs, c, workers);
  write_csv(fs::path(c.out) / "evaluate.csv", jobs);
  const Json sum = summary(c, jobs);
  write_json_file(fs::path(c.out) / "summary.json", sum);
  if (c.plots) write_plots(c.out, c, sum, jobs);
  for (const Job& j : jobs)
    if (!j.skipped.empty()) std::printf("skipped %s: %s\n", j.file.c_str(), j.skipped.c_str());
  print_refused(jobs);
  for (DriveMode m : c.modes) {
    const Json& mj = sum["modes"][to_string(m)];
    std::printf("%s: %d scenarios", to_string(m), mj["scenarios"].get<int>());
    for (const char* o : kOutcomes) std::printf(", %s %d", o, mj["outcomes"][o].get<int>());
    std::printf(", success rate %.2f\n", mj["success_rate"].get<double>());
  }
  std::printf("wrote %s/evaluate.csv and summary.json%s\n", c.out.c_str(), c.plots ? " and the plots" : "");
  return 0;
}

}  // namespace umbra::cli
