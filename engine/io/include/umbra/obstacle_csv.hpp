// Obstacles from an object list over time (io component): a CSV with the
// header columns step,id,type,x,y,orientation,length,width,velocity (any
// order, more allowed), one row per obstacle and time step; for recorded
// perception output or maps that carry no obstacles (umbra run/drive/compare
// --obstacles FILE.csv). Units: metres, radians (CCW from +x), m/s; x, y the
// centre in the map's frame; step counts the scenario's time steps.
//
// Optional columns: `radius` (a row with radius > 0 is a circle of that
// radius; length and width may then be 0) and `polygon` (vertices in the
// obstacle's own frame, "x y;x y;...", at least 3; replaces the box).
// Semantics (docs/inputs.md, "Object lists"):
//   - `type` is a CommonRoad obstacle type (car, truck, bus, bicycle,
//     pedestrian, motorcycle, parkedVehicle, ...; any case); an unknown name
//     reads as unknown with a warning.
//   - Rows of one id may be interleaved with others' but their steps must
//     increase. An id with several rows is a dynamic obstacle that exists
//     from its first to its last row; steps missing in between are
//     interpolated (Obstacle::pose_at), with one warning per obstacle. An id
//     with a single row is static: it stands there for the whole scenario.
//   - The shape is the first row's; a later row whose size differs by more
//     than kShapeChangeToleranceM is a warning (perception sizes jitter), and
//     the largest box is kept: larger occluders and collision boxes err on
//     the safe side.
#pragma once

#include <istream>
#include <string>
#include <vector>

#include "umbra/scenario.hpp"

namespace umbra {

struct ObstacleCsvLimits {
  std::size_t max_rows = 10'000'000;        // the file is read whole
  std::size_t max_obstacles = 100'000;      // distinct ids
  double max_abs_coordinate_m = 1e8;        // as the scenario readers
  int max_time_step = 10'000'000;           // as the scenario readers
  std::size_t max_polygon_vertices = 1024;  // per row
};

// The obstacles of the file, sorted by id; warnings ("FILE:LINE: what") are
// appended to `warnings`. Throws InputError with file and line.
std::vector<Obstacle> read_obstacle_csv(const std::string& path, std::vector<std::string>& warnings,
                                        const ObstacleCsvLimits& limits = {});
// The same from a stream; `name` stands for the file in messages.
std::vector<Obstacle> read_obstacle_csv(std::istream& in, const std::string& name, std::vector<std::string>& warnings,
                                        const ObstacleCsvLimits& limits = {});

// Adds `extra` to the scenario's obstacles. Throws InputError (naming
// `extra_file`) when an id is already used by an obstacle of the scenario.
void add_obstacles(Scenario& sc, std::vector<Obstacle> extra, const std::string& extra_file);

}  // namespace umbra
