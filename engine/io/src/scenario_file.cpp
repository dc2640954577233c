// The format dispatcher (scenario_file.hpp).
#include "umbra/scenario_file.hpp"

#include "xml_input.hpp"

namespace umbra {

ScenarioFile read_scenario_file(const std::string& path, const ScenarioFileOptions& opt) {
  const std::string xml = io_detail::read_file_bounded(path, opt.limits.max_file_bytes);
  ScenarioFile out;
  if (io_detail::root_element_name(xml) == "osm") {
    Lanelet2Map m = read_lanelet2_string(xml, path, opt.lanelet2, opt.limits);
    out.format = ScenarioFormat::Lanelet2;
    out.scenario = std::move(m.scenario);
    out.occluder_segments = std::move(m.occluder_segments);
  } else {
    out.scenario = read_commonroad_string(xml, path, opt.limits);
  }
  return out;
}

}  // namespace umbra
