// umbra.evaluate_scenario, umbra.evaluation_files, umbra.evaluation_csv_header and _row:
// the rows of `umbra evaluate` (umbra/evaluate.hpp), for umbra.sweep.
#include <pybind11/stl.h>

#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "umbra/config_yaml.hpp"
#include "umbra/evaluate_file.hpp"
#include "umbra/memory.hpp"

namespace umbra {
namespace py_binding {
namespace {

namespace py = pybind11;

py::dict row_dict(const EvaluationRow& r) {
  py::dict d;
  d["scenario"] = r.scenario;
  d["mode"] = r.mode;
  d["outcome"] = r.outcome;
  d["reason"] = r.reason;
  d["steps"] = r.steps;
  d["min_velocity_mps"] = r.min_velocity_mps;
  d["time_to_goal_s"] = r.time_to_goal_s;
  d["planning_us_p50"] = r.us_p50;
  d["planning_us_p99"] = r.us_p99;
  d["planning_us_max"] = r.us_max;
  d["csv"] = evaluation_csv_row(r);
  return d;
}

EvaluationOptions evaluation_options(const std::vector<std::string>& modes, int steps, const std::string& profile,
                                     const std::optional<std::string>& config_file, int threads, double goal_weight) {
  EvaluationOptions o;
  o.modes.clear();
  for (const std::string& name : modes) {
    const std::optional<DriveMode> m = drive_mode_from_string(name);
    if (!m)
      throw std::invalid_argument("mode must be ours, notrack, baseline, omniscient or frenetix-occlusion, got '" +
                                  name + "'");
    o.modes.push_back(*m);
  }
  if (steps < -1) throw std::invalid_argument("steps must be -1 (no limit) or >= 0, got " + std::to_string(steps));
  if (threads < 0) throw std::invalid_argument("threads must be >= 0, got " + std::to_string(threads));
  if (!(goal_weight >= 0) || !std::isfinite(goal_weight))
    throw std::invalid_argument("goal_weight must be a finite number >= 0, got " + std::to_string(goal_weight));
  o.planner.w_goal_late = goal_weight;
  o.steps = steps;
  o.cfg = config_file ? config_from_yaml_file(*config_file, profile) : profile_config_or_input_error(profile, "");
  o.cfg.threads = threads;
  return o;
}

py::dict evaluate(const std::string& file, const std::vector<std::string>& modes, int steps, const std::string& profile,
                  const std::optional<std::string>& config_file, int threads, double goal_weight) {
  const EvaluationOptions o = evaluation_options(modes, steps, profile, config_file, threads, goal_weight);
  ScenarioEvaluation ev;
  {
    const py::gil_scoped_release no_gil;  // a drive takes seconds: other Python threads run meanwhile
    ev = evaluate_scenario_file(file, o);
  }
  py::dict d;
  d["file"] = ev.file;
  d["skipped"] = ev.skipped;
  py::list rows;
  for (const EvaluationRow& r : ev.rows) rows.append(row_dict(r));
  d["rows"] = rows;
  return d;
}

std::vector<std::pair<std::string, std::string>> evaluation_files(const std::vector<std::string>& inputs) {
  const std::vector<std::string> files = collect_scenario_files(inputs);
  const std::vector<std::string> skipped = skipped_copies(files);
  std::vector<std::pair<std::string, std::string>> out;
  for (std::size_t i = 0; i < files.size(); ++i) out.emplace_back(files[i], skipped[i]);
  return out;
}

std::string csv_row(const std::string& scenario, const std::string& mode, const std::string& outcome,
                    const std::string& reason, int steps, double min_velocity_mps, double time_to_goal_s,
                    double planning_us_p50, double planning_us_p99, double planning_us_max) {
  return evaluation_csv_row(EvaluationRow{scenario, mode, outcome, reason, steps, min_velocity_mps, time_to_goal_s,
                                          planning_us_p50, planning_us_p99, planning_us_max});
}

}  // namespace

void bind_evaluate(py::module_& m) {
  m.def("evaluate_scenario", &evaluate, py::arg("path"), py::arg("modes") = std::vector<std::string>{"ours"},
        py::arg("steps") = -1, py::arg("profile") = "paper", py::arg("config_file") = std::nullopt,
        py::arg("threads") = 1, py::arg("goal_weight") = PlannerConfig{}.w_goal_late,
        "Drive one CommonRoad file in closed loop in each mode, as `umbra evaluate` does (goal_weight: its "
        "--goal-weight): a dict with 'file', "
        "'skipped' (non-empty: not evaluated, e.g. 'no planning problem') and 'rows' (one dict per mode with "
        "evaluate.csv's columns and 'csv', the row's line). A file that cannot be read or driven gives rows with "
        "outcome 'refused' and the reason; a bad mode, profile or config file raises");
  m.def("evaluation_files", &evaluation_files, py::arg("inputs"),
        "The files `umbra evaluate INPUTS...` evaluates, in its order, as (file, skipped) pairs: directories' *.xml "
        "recursively in sorted order; skipped is 'same content as F' for a copy, else ''. Raises InputError for "
        "an input that does not exist");
  m.def("retain_freed_memory", &retain_freed_memory,
        "Keep memory freed by one load for the next instead of handing it back to the kernel (glibc's trim and mmap "
        "thresholds; umbra/memory.hpp), as the umbra program does: for a process that evaluates one scenario after "
        "another. Process-wide; False where the C library has no such setting. umbra.sweep's workers call it");
  m.def("evaluation_csv_header", &evaluation_csv_header, "evaluate.csv's header line (no line break)");
  m.def("evaluation_csv_row", &csv_row, py::arg("scenario"), py::arg("mode"), py::arg("outcome"),
        py::arg("reason") = "", py::arg("steps") = 0, py::arg("min_velocity_mps") = 0.0,
        py::arg("time_to_goal_s") = -1.0, py::arg("planning_us_p50") = 0.0, py::arg("planning_us_p99") = 0.0,
        py::arg("planning_us_max") = 0.0,
        "One row's line of evaluate.csv (no line break), as umbra evaluate writes it");
}

}  // namespace py_binding
}  // namespace umbra
