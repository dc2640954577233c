// Occupancy grid maps in the ROS map_server format (io component, yaml-cpp),
// read without ROS: a YAML file naming a PGM image. docs/inputs.md,
// "Occupancy grids".
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "umbra/scenario.hpp"

namespace umbra {

// Limits of what the reader accepts (InputError beyond): the YAML file's
// bytes, and the image's bytes (P2 spells each pixel in up to 6 characters).
// The pixel count is bounded by kMaxOccupancyGridCells
// (umbra/occupancy_segments.hpp).
inline constexpr std::size_t kMaxOccupancyYamlBytes = std::size_t{1} << 20;
inline constexpr std::size_t kMaxOccupancyImageBytes = std::size_t{1} << 30;

// A grid as nav_msgs/OccupancyGrid holds it: cells[j * width + i], row j = 0
// the BOTTOM of the map (the image's last row), values 0..100 or -1
// (unknown), as map_server's `mode` makes them; cells >= occupied_threshold
// are the occupied ones (those with p > occupied_thresh).
struct OccupancyGridMap {
  std::vector<std::int8_t> cells;
  int width = 0, height = 0;
  double resolution_m = 0;  // cell edge
  Vec2 origin{0, 0};        // world position of the map's lower-left corner
  double yaw_rad = 0;       // rotation of the grid about `origin`
  int occupied_threshold = 100;
  std::string image;  // the image's path as resolved
};

// Reads the YAML (keys: image, resolution, origin [x, y, yaw] (or [x, y]);
// optional occupied_thresh 0.65, free_thresh 0.196, negate 0, mode
// trinary|scale|raw; other keys are ignored) and its PGM image, a path
// relative to the YAML's folder unless absolute (P5 with maxval up to 255
// or 65535 (two bytes, most significant first), or P2; comments anywhere in
// the header). Semantics as map_server: p = (maxval - value) / maxval, or
// value / maxval with negate; occupied when p > occupied_thresh, free when
// p < free_thresh, else unknown (trinary) or 99 (p - free) / (occ - free)
// (scale); raw keeps values 0..100 as the occupancy (others unknown, never
// negated). Throws InputError naming the file and the place (YAML line,
// PGM byte offset or row): malformed YAML, a missing or bad key, a
// non-positive resolution, thresholds outside [0, 1], a missing image,
// images other than PGM (PNG, PBM, PPM, PAM), a bad header, a maxval
// outside 1..65535, more than kMaxOccupancyGridCells pixels, truncated pixel
// data, a value above maxval, files beyond the byte limits above.
OccupancyGridMap read_occupancy_grid(const std::string& yaml_path);

// The same from text in memory: `yaml` (named `yaml_name` in messages) and
// the image's bytes (named `image_name`); `image` in the YAML is not opened.
OccupancyGridMap occupancy_grid_from_memory(const std::string& yaml, const std::string& yaml_name,
                                            std::string_view image, const std::string& image_name);

// read_occupancy_grid() converted by occupancy_grid_segments(): the
// boundary of the occupied cells, world frame, for set_static_segments.
std::vector<std::array<Vec2, 2>> occupancy_grid_file_segments(const std::string& yaml_path);

}  // namespace umbra
