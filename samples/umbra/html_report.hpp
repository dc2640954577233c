// umbra report: one self-contained HTML page of a run's or drive's output
// directory (steps.csv, summary.json, frames/step_NNNN.png): a step slider
// over the frames, the curves of steps.csv with a cursor at the slider's
// step, and the run's parameters and summary. Script, style and data are in
// the page; frames are referenced relatively (frames/...), so the page stays
// small and works offline. Every string from the input files is shown as
// text (HTML-escaped, or JSON that cannot close its script element), and a
// Content-Security-Policy lets only the page's own script and style run.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace umbra::cli {

// Writes DIR/report.html (under a temporary name, renamed when complete).
// Throws InputError naming the file (and line) when DIR lacks steps.csv or
// summary.json or either is malformed (truncated, not numbers, not JSON).
void write_html_report(const std::filesystem::path& dir);

// steps.csv: the column names of its header and, per column, the value of
// every row (NaN and infinities as written).
struct StepsTable {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> values;  // values[column][row]
  std::size_t rows() const { return values.empty() ? 0 : values[0].size(); }
  // The column's values; null when there is no such column.
  const std::vector<double>* column(std::string_view name) const;
};
// Reads a steps.csv: a header with a `step` column, then rows of numbers
// with as many fields, steps increasing, each line ended. Throws InputError
// with the file and line of the first defect.
StepsTable read_steps_csv(const std::filesystem::path& file);
// Reads a summary.json: one JSON object (key order kept; bytes that are not
// UTF-8 read as U+FFFD). Throws InputError with the file and line.
nlohmann::ordered_json read_summary_json(const std::filesystem::path& file);
// Frames per second that play the run in real time: one over the median
// time_s step of steps.csv; 10 without a usable time_s column.
double real_time_fps(const StepsTable& steps);

// The frames of a frames directory: files named step_NNNN.png, by step
// (numbers may have gaps; other files are ignored). Empty when the directory
// does not exist.
struct StepFrame {
  int step;
  std::filesystem::path path;
};
std::vector<StepFrame> list_step_frames(const std::filesystem::path& frames_dir);

// Text for an HTML text node or a quoted attribute value: & < > " ' as
// character references.
std::string html_escape(std::string_view s);
// `j` as JSON text that is safe inside a <script> element: < > & and
// U+2028/U+2029 as \u escapes (the text cannot end the element or open a
// comment), bytes that are not UTF-8 as U+FFFD.
std::string script_json(const nlohmann::ordered_json& j);
// The Content-Security-Policy source that allows exactly this inline script
// or style: 'sha256-<base64 of SHA-256(text)>'.
std::string csp_hash_source(std::string_view text);

}  // namespace umbra::cli
