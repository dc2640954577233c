// Small helpers for the programs' outputs: percentiles, JSON (nlohmann-json)
// and CSV fields.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace umbra::cli {

// Objects keep their keys in insertion order, as the docs list them.
using Json = nlohmann::ordered_json;

// The q-quantile (nearest rank) of v; 0 for an empty v.
double percentile(std::vector<double> v, double q);
// A number as JSON: finite numbers as they are (shortest round-trip text);
// JSON has no infinity, so +-inf become the strings "inf" / "-inf" (Python's
// float() reads them) and NaN becomes null.
Json json_number(double v);
// `j` as indented JSON text; bytes that are not UTF-8 (a file name can hold
// any) become U+FFFD, so the text always parses.
std::string json_text(const Json& j);
// Writes json_text(j) to `path` under a temporary name, renamed when complete.
void write_json_file(const std::filesystem::path& path, const Json& j);
// One CSV field (RFC 4180): quoted when it holds a comma, a quote or a line
// break, with quotes doubled.
std::string csv_field(const std::string& s);

}  // namespace umbra::cli
