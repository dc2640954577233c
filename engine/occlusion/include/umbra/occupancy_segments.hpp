// Static occluders from an occupancy grid held in memory (no I/O): the ROS
// nav_msgs/OccupancyGrid layout, for a map loaded at start-up
// (read_occupancy_grid(), umbra/occupancy_grid.hpp) or a live grid
// (Engine::set_occupancy_grid).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "umbra/scenario.hpp"

namespace umbra {

// Grids larger than this many cells are refused (std::invalid_argument in
// code, InputError from a file): 2^28 cells is 16 km x 16 km at 1 m, and the
// conversion's scratch (one byte a cell) stays below 300 MB.
inline constexpr std::int64_t kMaxOccupancyGridCells = std::int64_t{1} << 28;

// The boundary of the occupied cells as world-frame segments for
// OcclusionModel::set_static_segments / Engine::set_static_segments.
//
// `cells`: width * height values in OccupancyGrid order: cell (i, j) is
// cells[j * width + i], i along the grid's x axis, j along its y axis, and
// row j = 0 is the BOTTOM of the map (smallest y; a PGM image's first row is
// its top, read_occupancy_grid() flips it). Values: occupancy probability
// 0..100, -1 unknown. A cell is occupied when its value >= occupied_threshold
// (1..100; costmap_2d's lethal test; 65 matches map_server's default
// occupied_thresh 0.65). Unknown cells count as free: an occluder must be
// known to block the view, and unmapped space (typically all around a map,
// and the road itself in a map made from a drive) would otherwise hide
// everything; what is not seen is tracked as occluded by the engine anyway.
//
// `origin`: world position of the outer corner of cell (0, 0), the map's
// lower-left corner (OccupancyGrid's info.origin, map_server's `origin`);
// `yaw_rad` the grid's rotation about it: cell (i, j)'s centre is
// origin + R(yaw) * resolution_m * (i + 0.5, j + 0.5).
//
// Returns only edges between an occupied and a non-occupied cell (or the
// grid's border), merged into maximal straight runs: a straight wall of n
// cells gives 4 segments. Deterministic order. Throws std::invalid_argument
// when width or height is not positive, width * height != cells.size() or
// exceeds kMaxOccupancyGridCells, resolution_m is not a positive finite
// number, origin or yaw_rad is not finite, or the threshold is outside
// 1..100. O(width * height) time and one byte a cell of scratch.
std::vector<std::array<Vec2, 2>> occupancy_grid_segments(std::span<const std::int8_t> cells, int width, int height,
                                                         double resolution_m, Vec2 origin, double yaw_rad,
                                                         int occupied_threshold);

}  // namespace umbra
