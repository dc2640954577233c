// umbra validate FILE...: what each CommonRoad scenario or Lanelet2 map
// holds, and its warnings.
#include <charconv>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <string>

#include "commands.hpp"
#include "inputs.hpp"
#include "options.hpp"
#include "umbra/error.hpp"
#include "umbra/road_network.hpp"
#include "umbra/route.hpp"
#include "umbra/scenario_file.hpp"

namespace umbra::cli {
namespace {

const char* kHelp =
    "usage: umbra validate [--origin LAT,LON] [--projection auto|local|utm] FILE...\n"
    "\n"
    "Reads each CommonRoad file (2020a or 2018b) or Lanelet2 map (.osm, told apart by\n"
    "content) and prints what it holds: lanelets by type, obstacles by type and role,\n"
    "time steps, planning problems (and whether a route to the goal exists); for a\n"
    "Lanelet2 map the links found (successors, neighbours) and the static occluder\n"
    "segments; then every warning. Exit 0 when every file is usable, 2 when one is not\n"
    "(\"error: FILE:LINE: what is wrong\" on stderr).\n"
    "\n"
    "  --origin LAT,LON    Lanelet2 maps in lat/lon: the projection's origin in degrees\n"
    "                      (default: the file's first node)\n"
    "  --projection P      auto (local_x/local_y tags when every lanelet node has them,\n"
    "                      else local), local (transverse Mercator around the origin) or\n"
    "                      utm (the origin's zone)\n";

std::string join_counts(const std::map<std::string, int>& m) {
  std::string s;
  for (const auto& [k, v] : m) s += (s.empty() ? "" : ", ") + k + " " + std::to_string(v);
  return s.empty() ? "none" : s;
}

void print_links(const Scenario& sc, std::size_t occluder_segments) {
  int successors = 0, no_successor = 0, no_predecessor = 0, same = 0, opposite = 0;
  for (const Lanelet& l : sc.lanelets) {
    successors += static_cast<int>(l.successors.size());
    no_successor += l.successors.empty();
    no_predecessor += l.predecessors.empty();
    for (const auto& n : {l.adjacent_left, l.adjacent_right})
      if (n) (n->same_direction ? same : opposite) += 1;
  }
  std::printf(
      "  links: successors %d (lanelets without successor %d, without predecessor %d), "
      "neighbours same direction %d, opposite %d\n",
      successors, no_successor, no_predecessor, same, opposite);
  std::printf("  static occluder segments %zu\n", occluder_segments);
}

void print_scenario(const std::string& file, const ScenarioFile& in, const RoadNetwork& net,
                    std::vector<std::string>& warnings) {
  const Scenario& sc = in.scenario;
  std::map<std::string, int> lanelet_types, obstacle_types;
  for (const Lanelet& l : sc.lanelets) {
    if (l.types.empty()) ++lanelet_types["(no type)"];
    for (LaneletType t : l.types) ++lanelet_types[to_string(t)];
  }
  for (const Obstacle& o : sc.obstacles) ++obstacle_types[std::string(to_string(o.role)) + " " + to_string(o.type)];
  std::printf("%s\n", file.c_str());
  std::printf("  format %s, benchmark %s, dt %.3g s, %d time steps\n", sc.version.empty() ? "?" : sc.version.c_str(),
              sc.benchmark_id.c_str(), sc.dt_s, sc.last_step() + 1);
  std::printf("  lanelets %zu: %s\n", sc.lanelets.size(), join_counts(lanelet_types).c_str());
  if (in.format == ScenarioFormat::Lanelet2) print_links(sc, in.occluder_segments.size());
  std::printf("  traffic signs %zu, traffic lights %zu, intersections %zu\n", sc.traffic_signs.size(),
              sc.traffic_lights.size(), sc.intersections.size());
  std::printf("  obstacles %zu: %s\n", sc.obstacles.size(), join_counts(obstacle_types).c_str());
  if (!sc.phantoms.empty()) std::printf("  phantom obstacles %zu (occupancy sets; not replayed)\n", sc.phantoms.size());
  std::printf("  planning problems %zu\n", sc.planning_problems.size());
  for (const PlanningProblem& pp : sc.planning_problems) {
    std::string route;
    try {
      Route r = plan_route(net, pp, file);
      route = std::to_string(r.lanes.size()) + " lanelets, " + std::to_string(static_cast<int>(r.reference.length())) +
              " m" + (r.reaches_goal ? "" : " (goal has no position: straightest chain)");
    } catch (const InputError& e) {
      route = std::string("none (") + e.what() + ")";
      warnings.push_back(e.what());
    }
    std::printf("    %lld: %zu goal state(s), route %s\n", static_cast<long long>(pp.id), pp.goal_states.size(),
                route.c_str());
  }
}

}  // namespace

int cmd_validate(const Args& args) {
  std::vector<std::string> files;
  MapOptions map;
  const auto stop = parse_or_exit(
      [&] {
        OptionSet set("validate");
        map.add_to(set.app());
        set.app().add_option("FILE", files)->required();
        set.parse(args);
      },
      kHelp);
  if (stop) return *stop;
  const ScenarioFileOptions opt = map.file_options();
  int rc = 0;
  for (const std::string& file : files) {
    try {
      ScenarioFile in = read_scenario_file(file, opt);
      RoadNetwork net(in.scenario);
      std::vector<std::string> warnings = in.scenario.warnings;
      warnings.insert(warnings.end(), net.warnings().begin(), net.warnings().end());
      print_scenario(file, in, net, warnings);
      std::printf("  warnings %zu\n", warnings.size());
      for (const std::string& w : warnings) std::printf("    warning: %s\n", w.c_str());
    } catch (const InputError& e) {
      print_error(e.what());
      rc = kExitBadInput;
    }
  }
  return rc;
}

}  // namespace umbra::cli
