// Every parameter of the grid engine, with its default and unit. `umbra config`
// prints them as YAML; `--config FILE.yaml` reads them back.
#pragma once

#include <cstddef>
#include <string>

namespace umbra {

struct EngineConfig {
  double resolution_m = 0.25;        // lane grid cell size along s and across d
  double sensor_range_m = 60.0;      // sensor disc radius
  double sensor_fov_deg = 360.0;     // field of view, centred on the ego heading
  double sensor_height_m = 1.5;      // for static occluders from an OctoMap
  double occluder_band_m = 1.0;      // voxels within +- this of the sensor height occlude
  bool bicycles_occlude = false;     // the reference lets bicycles not occlude
  bool tracking = true;              // false: occluded = not visible, each step
  int update_every = 1;              // tracking updates every K steps (dt = K * scenario dt)
  // Propagation speed of hidden road users by lanelet type (m/s).
  double speed_urban_mps = 20.0 / 3.6;
  double speed_sidewalk_mps = 1.5;   // sidewalks and crosswalks, both directions
  double speed_country_mps = 80.0 / 3.6;
  double speed_highway_mps = 100.0 / 3.6;
  double speed_other_mps = 20.0 / 3.6;
  bool speed_from_limit = false;     // use a lanelet's speed limit where it has one
  double lateral_speed_mps = 0.0;    // spread across the lane
  std::size_t max_cells = 50'000'000;  // budget: scenarios needing more are rejected
  int max_columns = 512;             // budget: widest lane in cells
  int threads = 0;                   // 0: all cores
};

// YAML with one commented line per parameter.
std::string config_to_yaml(const EngineConfig& c);
// Throws InputError (file, line) for unknown keys or bad values.
EngineConfig config_from_yaml_file(const std::string& path);

}  // namespace umbra
