// Reading CommonRoad XML (formats 2020a and 2018b), leniently where the meaning
// is clear, strictly where it is not. Throws InputError on unusable input.
#pragma once

#include <string>
#include <string_view>

#include "umbra/scenario.hpp"

namespace umbra {

struct ReaderLimits {
  // Files larger than this are rejected before parsing, to bound memory.
  std::size_t max_file_bytes = 256u << 20;
  // Coordinates beyond this magnitude are rejected as absurd (UTM northings
  // reach about 1e7 m, so this leaves room for projected maps).
  double max_abs_coordinate_m = 1e8;
  // Time steps beyond this are rejected (an hour at 0.1 s is 36,000).
  int max_time_step = 10'000'000;
};

Scenario read_commonroad_file(const std::string& path, const ReaderLimits& limits = {});
// `name` is used in messages in place of a file path.
Scenario read_commonroad_string(std::string_view xml, const std::string& name, const ReaderLimits& limits = {});

}  // namespace umbra
