// Evaluation of a scenario set in closed loop, one row per (scenario, mode):
// what `umbra evaluate` tabulates and `umbra.sweep` distributes. The row
// computation and its CSV text live here so that the CLI and the Python
// module write the same bytes (docs/outputs.md, "evaluate.csv").
// Reading a scenario file is the io component's: evaluate_scenario_file()
// in umbra/evaluate_file.hpp.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "umbra/closed_loop.hpp"
#include "umbra/config.hpp"
#include "umbra/scenario.hpp"

namespace umbra {

// The mode named as to_string(DriveMode) spells it; nullopt for another name.
std::optional<DriveMode> drive_mode_from_string(const std::string& name);

struct EvaluationOptions {
  std::vector<DriveMode> modes{DriveMode::Ours};
  int steps = -1;         // at most this many steps per drive (-1: until the end)
  EngineConfig cfg;       // cfg.threads: the threads of each drive
  PlannerConfig planner;  // every drive's planner (the desired speed stays each problem's)
};

// One drive's row of evaluate.csv. outcome: to_string(DriveOutcome) or
// "refused" (the file could not be read or driven; reason says why).
struct EvaluationRow {
  std::string scenario, mode, outcome, reason;
  int steps = 0;
  double min_velocity_mps = 0, time_to_goal_s = -1, us_p50 = 0, us_p99 = 0, us_max = 0;
};

// One scenario's evaluation: a row per mode, or why it was skipped.
struct ScenarioEvaluation {
  std::string file;
  std::string skipped;  // non-empty: not evaluated, and why
  std::vector<EvaluationRow> rows;
  std::vector<double> cycle_us;  // every planning cycle's time, all modes
};

// Drives `sc` (read from `file`) in mode m; an exception from the drive (a
// scenario it cannot drive, a misconfiguration) becomes a refused row.
// Appends the planning cycles' times to *cycle_us when given.
EvaluationRow evaluate_drive(const Scenario& sc, const std::string& file, DriveMode m, const EvaluationOptions& o,
                             std::vector<double>* cycle_us = nullptr);

// Every mode of o on `sc`: skipped ("no planning problem") when sc has none.
ScenarioEvaluation evaluate_scenario(const Scenario& sc, const std::string& file, const EvaluationOptions& o);

// The rows for a file that could not be read: one refused row per mode.
ScenarioEvaluation refused_scenario(const std::string& file, const std::string& reason, const EvaluationOptions& o);

// The files to evaluate: given files as they are, directories' *.xml
// recursively, each directory's in sorted order. Throws InputError for an
// input that does not exist or a directory that cannot be listed.
std::vector<std::string> collect_scenario_files(const std::vector<std::string>& inputs);

// Per file, in order: empty, or why it is skipped ("same content as F" for a
// file with the bytes of one listed before: the shared scenario folders hold
// copies). An unreadable file is not skipped (its evaluation reports it).
std::vector<std::string> skipped_copies(const std::vector<std::string>& files);

// The q-quantile (nearest rank) of v; 0 for an empty v.
double evaluation_percentile(std::vector<double> v, double q);

// One CSV field (RFC 4180): quoted when it holds a comma, a quote or a line
// break, with quotes doubled.
std::string csv_field(const std::string& s);

// evaluate.csv's header line and one row's line (RFC 4180 fields; both
// without the line break).
std::string evaluation_csv_header();
std::string evaluation_csv_row(const EvaluationRow& r);

}  // namespace umbra
