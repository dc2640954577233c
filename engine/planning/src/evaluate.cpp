#include "umbra/evaluate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <utility>

#include "umbra/error.hpp"

namespace umbra {
namespace {

constexpr DriveMode kModes[] = {DriveMode::Ours, DriveMode::NoTrack, DriveMode::Baseline, DriveMode::Omniscient,
                                DriveMode::FrenetixOcclusion};

// Files are compared in chunks, never read whole: a set may hold a file of
// any size (the reader refuses those beyond its limit, but only after this).
constexpr std::size_t kChunkBytes = 1 << 16;

// A file's size and FNV-1a hash of its bytes; nullopt when it cannot be read.
std::optional<std::pair<std::uintmax_t, std::uint64_t>> content_key(const std::string& path) {
  constexpr std::uint64_t kFnvOffset = 14695981039346656037ull, kFnvPrime = 1099511628211ull;
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::vector<char> buf(kChunkBytes);
  std::uint64_t h = kFnvOffset;
  std::uintmax_t size = 0;
  while (in.read(buf.data(), static_cast<std::streamsize>(buf.size())) || in.gcount() > 0) {
    const auto n = static_cast<std::size_t>(in.gcount());
    for (std::size_t i = 0; i < n; ++i) h = (h ^ static_cast<unsigned char>(buf[i])) * kFnvPrime;
    size += n;
  }
  if (in.bad()) return std::nullopt;
  return std::make_pair(size, h);
}

// Whether two files hold the same bytes (a hash match confirmed).
bool same_bytes(const std::string& a, const std::string& b) {
  std::ifstream ia(a, std::ios::binary), ib(b, std::ios::binary);
  std::vector<char> ba(kChunkBytes), bb(kChunkBytes);
  while (ia && ib) {
    ia.read(ba.data(), static_cast<std::streamsize>(ba.size()));
    ib.read(bb.data(), static_cast<std::streamsize>(bb.size()));
    if (ia.gcount() != ib.gcount() || !std::equal(ba.begin(), ba.begin() + ia.gcount(), bb.begin())) return false;
  }
  return ia.eof() && ib.eof() && !ia.bad() && !ib.bad();
}

void append_reason(std::string& reason, const std::string& more) { reason += (reason.empty() ? "" : "; ") + more; }

}  // namespace

std::optional<DriveMode> drive_mode_from_string(const std::string& name) {
  for (DriveMode m : kModes)
    if (name == to_string(m)) return m;
  return std::nullopt;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

double evaluation_percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::min(v.size() - 1, i == 0 ? 0 : i - 1)];
}

EvaluationRow evaluate_drive(const Scenario& sc, const std::string& file, DriveMode m, const EvaluationOptions& o,
                             std::vector<double>* cycle_us) {
  constexpr double kP50 = 0.5, kP99 = 0.99;
  EvaluationRow row;
  row.scenario = file;
  row.mode = to_string(m);
  DriveOptions d;
  d.mode = m;
  d.steps = o.steps;
  d.cfg = o.cfg;
  d.planner = o.planner;
  try {
    const DriveResult r = drive(sc, d);
    row.outcome = to_string(r.outcome);
    for (const std::string& w : r.warnings) append_reason(row.reason, w);
    if (r.collision)
      append_reason(row.reason, "obstacle " + std::to_string(r.collision_obstacle) + " at step " +
                                    std::to_string(r.collision_step));
    row.steps = static_cast<int>(r.steps.size());
    row.min_velocity_mps = r.min_velocity_mps;
    row.time_to_goal_s = r.time_to_goal_s;
    std::vector<double> us;
    for (const DriveStep& s : r.steps)
      if (s.module_ran) us.push_back(s.step_us);
    row.us_p50 = evaluation_percentile(us, kP50);
    row.us_p99 = evaluation_percentile(us, kP99);
    row.us_max = us.empty() ? 0 : *std::max_element(us.begin(), us.end());
    if (cycle_us) cycle_us->insert(cycle_us->end(), us.begin(), us.end());
  } catch (const std::exception& e) {  // InputError, a misconfiguration, a length limit: refused
    row.outcome = "refused";
    row.reason = e.what();
  }
  return row;
}

ScenarioEvaluation evaluate_scenario(const Scenario& sc, const std::string& file, const EvaluationOptions& o) {
  ScenarioEvaluation ev;
  ev.file = file;
  if (sc.planning_problems.empty()) {
    ev.skipped = "no planning problem";
    return ev;
  }
  for (DriveMode m : o.modes) ev.rows.push_back(evaluate_drive(sc, file, m, o, &ev.cycle_us));
  return ev;
}

ScenarioEvaluation refused_scenario(const std::string& file, const std::string& reason, const EvaluationOptions& o) {
  ScenarioEvaluation ev;
  ev.file = file;
  for (DriveMode m : o.modes) ev.rows.push_back(EvaluationRow{file, to_string(m), "refused", reason});
  return ev;
}

std::vector<std::string> collect_scenario_files(const std::vector<std::string>& inputs) {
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

std::vector<std::string> skipped_copies(const std::vector<std::string>& files) {
  std::vector<std::string> skipped(files.size());
  std::map<std::pair<std::uintmax_t, std::uint64_t>, std::vector<std::string>> seen;  // (size, hash) -> files
  for (std::size_t i = 0; i < files.size(); ++i) {
    const std::optional<std::pair<std::uintmax_t, std::uint64_t>> key = content_key(files[i]);
    if (!key) continue;  // unreadable: its evaluation reports it
    std::vector<std::string>& same_key = seen[*key];
    for (const std::string& earlier : same_key)
      if (same_bytes(earlier, files[i])) {
        skipped[i] = "same content as " + earlier;
        break;
      }
    if (skipped[i].empty()) same_key.push_back(files[i]);
  }
  return skipped;
}

std::string evaluation_csv_header() {
  return "scenario,mode,outcome,reason,steps,min_velocity_mps,time_to_goal_s,planning_us_p50,planning_us_p99,"
         "planning_us_max";
}

std::string evaluation_csv_row(const EvaluationRow& r) {
  constexpr std::size_t kNumbersChars = 200;
  char nums[kNumbersChars];
  std::snprintf(nums, sizeof nums, "%d,%.4f,%.2f,%.0f,%.0f,%.0f", r.steps, r.min_velocity_mps, r.time_to_goal_s,
                r.us_p50, r.us_p99, r.us_max);
  return csv_field(r.scenario) + "," + r.mode + "," + r.outcome + "," + csv_field(r.reason) + "," + nums;
}

}  // namespace umbra
