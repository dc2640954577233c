// One entry point for the programs: a CommonRoad scenario or a Lanelet2 map,
// told apart by content (the root element), not by the file name.
#pragma once

#include <string>
#include <vector>

#include "umbra/commonroad.hpp"
#include "umbra/lanelet2.hpp"

namespace umbra {

struct ScenarioFileOptions {
  ReaderLimits limits;
  Lanelet2Options lanelet2;  // used for Lanelet2 maps only
};

enum class ScenarioFormat { CommonRoad, Lanelet2 };

struct ScenarioFile {
  ScenarioFormat format = ScenarioFormat::CommonRoad;
  Scenario scenario;
  // Static occluders the file holds (Lanelet2: buildings, walls, fences;
  // CommonRoad: none, its obstacles occlude through the replay). For
  // OcclusionModel::set_static_segments.
  std::vector<OccluderSegment> occluder_segments;
};

// Reads the file once: root <osm> is read as Lanelet2, anything else as
// CommonRoad (whose reader names the unexpected root). Throws InputError as
// read_commonroad_file and read_lanelet2_file do.
ScenarioFile read_scenario_file(const std::string& path, const ScenarioFileOptions& opt = {});

}  // namespace umbra
