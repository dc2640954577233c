// What run, drive and compare read besides their options: the scenario or
// map file, obstacles from an object list, static occluders from sensor-like
// files, and the ego's task given on the command line (docs/inputs.md).
//
//   InputOptions in;  in.add_to(app);                      // before parsing
//   Inputs inputs = load_inputs(file, in, cfg);             // after
//
// Order of application: read the file (CommonRoad or Lanelet2); add --obstacles; take the ego out of
// the obstacles (--ego-obstacle); set --start / --goal; collect the static
// occluder segments.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "umbra/config.hpp"
#include "umbra/ego_path.hpp"
#include "umbra/scenario.hpp"
#include "umbra/scenario_file.hpp"

namespace umbra::cli {

// --origin LAT,LON and --projection auto|local|utm: how a Lanelet2 map in
// latitude/longitude is projected (docs/inputs.md, "Coordinates").
struct MapOptions {
  std::string origin;
  std::string projection = "auto";
  void add_to(CLI::App& app);
  // After parsing (the options' validators have checked them).
  ScenarioFileOptions file_options() const;
};

struct InputOptions {
  MapOptions map;
  std::string obstacles;           // --obstacles FILE.csv
  std::optional<Id> ego_obstacle;  // --ego-obstacle ID
  std::string occluder_map;        // --occluder-map FILE.bt (OctoMap)
  std::string occupancy_grid;      // --occupancy-grid FILE.yaml (map_server YAML + PGM)
  std::string point_cloud;         // --point-cloud FILE.pcd
  std::string start;               // --start x,y,heading,velocity
  std::string goal;                // --goal x,y[,radius]
  void add_to(CLI::App& app);
  // The help lines of the options (for the commands' help texts).
  static const char* help();
};

// `help` with its "%s" replaced by InputOptions::help().
std::string with_input_help(const char* help);

struct Inputs {
  Scenario scenario;
  // World-frame segments of every static occluder given: the map's own
  // (Lanelet2 buildings, walls), the OctoMap, the occupancy grid, the point cloud.
  std::vector<std::array<Vec2, 2>> static_segments;
  // The ego's recorded motion, with --ego-obstacle (its states, every step
  // from its first to its last).
  std::optional<EgoPath> ego_path;
};

// Reads and combines the inputs. Throws InputError naming the file and line
// of what is unusable, UsageError for an option value that is malformed.
Inputs load_inputs(const std::string& file, const InputOptions& in, const EngineConfig& cfg);

// Where the goal of --goal x,y (without a radius) may be reached.
inline constexpr double kDefaultGoalRadiusM = 2.0;

}  // namespace umbra::cli
