// Small helpers for the programs' reports: percentiles, JSON strings.
#pragma once

#include <string>
#include <vector>

namespace umbra::cli {

// The q-quantile (nearest rank) of v; 0 for an empty v.
double percentile(std::vector<double> v, double q);
std::string json_escape(const std::string& s);

}  // namespace umbra::cli
