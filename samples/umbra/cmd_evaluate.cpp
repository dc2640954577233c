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
#include <iterator>
#include <limits>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "commands.hpp"
#include "options.hpp"
#include "output_file.hpp"
#include "render.hpp"
#include "report.hpp"
#include "umbra/closed_loop.hpp"
#include "umbra/commonroad.hpp"
#include "umbra/error.hpp"

namespace umbra::cli {
namespace {

const char* kEvaluateHelp =
    "usage: umbra evaluate DIR_OR_FILE... [options]\n"
    "\n"
    "Drives every scenario with a planning problem (directories are searched\n"
    "recursively for *.xml, in sorted order; files without a planning problem and\n"
    "copies of a file already listed are skipped and listed) in each mode, one\n"
    "scenario per worker. A file that cannot be read or driven is reported as\n"
    "outcome `refused` with the reason; the others are still evaluated. Results do\n"
    "not depend on --jobs.\n"
    "\n"
    "options:\n"
    "  --mode M               ours (default), notrack, baseline, omniscient,\n"
    "                         frenetix-occlusion; repeatable or a comma list\n"
    "  --profile P            paper (default) or strict\n"
    "  --config FILE.yaml     every engine and safety parameter (see umbra config)\n"
    "  --jobs N               scenarios at a time (default: all cores; each drive then\n"
    "                         uses one thread)\n"
    "  --steps N              at most N steps per drive\n"
    "  --out DIR              output folder (default out/evaluate): evaluate.csv,\n"
    "                         summary.json\n"
    "  --plots                also DIR/success_rate.png and DIR/latency.png\n"
    "  -h, --help             this help\n";

struct Cli {
  std::vector<std::string> inputs;
  std::vector<DriveMode> modes;
  EngineConfig cfg;
  int jobs = 0, steps = -1;
  std::string out = "out/evaluate";
  bool plots = false;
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
  set.parse(args);
  for (const std::string& m : modes) {
    const DriveMode dm = parse_mode(m);
    if (std::find(c.modes.begin(), c.modes.end(), dm) == c.modes.end()) c.modes.push_back(dm);
  }
  if (c.modes.empty()) c.modes.push_back(DriveMode::Ours);
  return c;
}

// The files to evaluate: given files as they are, directories' *.xml
// recursively, each directory's in sorted order. Throws InputError for an
// input that does not exist.
std::vector<std::string> collect_files(const std::vector<std::string>& inputs) {
  namespace fs = std::filesystem;
  std::vector<std::string> files;
  for (const std::string& in : inputs) {
    std::error_code ec;
    if (fs::is_directory(in, ec)) {
      std::vector<std::string> found;
      for (fs::recursive_directory_iterator it(in, ec), end; !ec && it != end; it.increment(ec))
        if (it->is_regular_file(ec) && it->path().extension() == ".xml") found.push_back(it->path().string());
      if (ec) throw InputError(in, 0, "cannot list the directory: " + ec.message());
      std::sort(found.begin(), found.end());
      files.insert(files.end(), found.begin(), found.end());
    } else if (fs::exists(in, ec)) {
      files.push_back(in);
    } else {
      throw InputError(in, 0, "no such file or directory");
    }
  }
  return files;
}

// One drive's row of evaluate.csv.
struct Row {
  std::string scenario, mode, outcome, reason;
  int steps = 0;
  double min_velocity_mps = 0, time_to_goal_s = -1, us_p50 = 0, us_p99 = 0, us_max = 0;
};

// One scenario's job: its rows (one per mode), or why it was skipped.
struct Job {
  std::string file;
  std::string skipped;  // non-empty: not evaluated, and why
  std::vector<Row> rows;
  std::vector<double> cycle_us;  // every planning cycle's time, all modes
};

// Files with the same bytes as one listed before are skipped (the shared
// scenario folders hold copies).
void skip_copies(std::vector<Job>& jobs) {
  std::map<std::string, std::string> first;  // content -> file
  for (Job& j : jobs) {
    std::ifstream in(j.file, std::ios::binary);
    if (!in) continue;  // unreadable: the job reports it
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto [it, fresh] = first.emplace(bytes, j.file);
    if (!fresh) j.skipped = "same content as " + it->second;
  }
}

Row drive_row(const Scenario& sc, const std::string& file, DriveMode m, const Cli& c, int threads,
              std::vector<double>& cycle_us) {
  Row row;
  row.scenario = file;
  row.mode = to_string(m);
  DriveOptions d;
  d.mode = m;
  d.steps = c.steps;
  d.cfg = c.cfg;
  d.cfg.threads = threads;
  try {
    const DriveResult r = drive(sc, d);
    row.outcome = to_string(r.outcome);
    for (const std::string& w : r.warnings) row.reason += (row.reason.empty() ? "" : "; ") + w;
    if (r.collision) {
      row.reason += std::string(row.reason.empty() ? "" : "; ") + "obstacle " + std::to_string(r.collision_obstacle) +
                    " at step " + std::to_string(r.collision_step);
    }
    row.steps = static_cast<int>(r.steps.size());
    row.min_velocity_mps = r.min_velocity_mps;
    row.time_to_goal_s = r.time_to_goal_s;
    std::vector<double> us;
    for (const DriveStep& s : r.steps)
      if (s.module_ran) us.push_back(s.step_us);
    row.us_p50 = percentile(us, 0.5);
    row.us_p99 = percentile(us, 0.99);
    row.us_max = us.empty() ? 0 : *std::max_element(us.begin(), us.end());
    cycle_us.insert(cycle_us.end(), us.begin(), us.end());
  } catch (const std::exception& e) {  // InputError, a misconfiguration, a length limit: refused
    row.outcome = "refused";
    row.reason = e.what();
  }
  return row;
}

// A job: read the file (skipped without a planning problem), then one drive per mode.
void run_job(Job& j, const Cli& c, int threads) {
  if (!j.skipped.empty()) return;
  Scenario sc;
  try {
    sc = read_commonroad_file(j.file);
  } catch (const std::exception& e) {
    for (DriveMode m : c.modes) j.rows.push_back(Row{j.file, to_string(m), "refused", e.what()});
    return;
  }
  if (sc.planning_problems.empty()) {
    j.skipped = "no planning problem";
    return;
  }
  for (DriveMode m : c.modes) j.rows.push_back(drive_row(sc, j.file, m, c, threads, j.cycle_us));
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
  const int threads_per_drive = workers > 1 ? 1 : c.cfg.threads;
  const bool bar = isatty(STDERR_FILENO) != 0;
  std::atomic<std::size_t> next{0}, done{0};
  std::mutex print;
  auto work = [&] {
    for (std::size_t i = next++; i < jobs.size(); i = next++) {
      run_job(jobs[i], c, threads_per_drive);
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
  csv << "scenario,mode,outcome,reason,steps,min_velocity_mps,time_to_goal_s,planning_us_p50,planning_us_p99,"
         "planning_us_max\n";
  for (const Job& j : jobs)
    for (const Row& r : j.rows) {
      char nums[200];
      std::snprintf(nums, sizeof nums, "%d,%.4f,%.2f,%.0f,%.0f,%.0f", r.steps, r.min_velocity_mps, r.time_to_goal_s,
                    r.us_p50, r.us_p99, r.us_max);
      csv << csv_field(r.scenario) << "," << r.mode << "," << r.outcome << "," << csv_field(r.reason) << "," << nums
          << "\n";
    }
  f.commit();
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
      for (const Row& r : job.rows)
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
  for (const std::string& f : collect_files(c.inputs)) jobs.push_back(Job{f, {}, {}, {}});
  skip_copies(jobs);
  const int hw = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int workers = std::clamp(c.jobs > 0 ? c.jobs : hw, 1, std::max(1, static_cast<int>(jobs.size())));
  run_jobs(jobs, c, workers);
  namespace fs = std::filesystem;
  make_output_dir(c.out);
  write_csv(fs::path(c.out) / "evaluate.csv", jobs);
  const Json sum = summary(c, jobs);
  write_json_file(fs::path(c.out) / "summary.json", sum);
  if (c.plots) write_plots(c.out, c, sum, jobs);
  for (const Job& j : jobs)
    if (!j.skipped.empty()) std::printf("skipped %s: %s\n", j.file.c_str(), j.skipped.c_str());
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
