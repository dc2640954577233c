// umbra validate FILE...: what each CommonRoad file holds, and its warnings.
#include <cstdio>
#include <iostream>
#include <map>
#include <string>

#include "commands.hpp"
#include "options.hpp"
#include "umbra/commonroad.hpp"
#include "umbra/error.hpp"
#include "umbra/road_network.hpp"
#include "umbra/route.hpp"

namespace umbra::cli {
namespace {

const char* kHelp =
    "usage: umbra validate FILE...\n"
    "\n"
    "Reads each CommonRoad file (2020a or 2018b) and prints what it holds: lanelets by\n"
    "type, obstacles by type and role, time steps, planning problems (and whether a\n"
    "route to the goal exists), then every warning. Exit 0 when every file is usable,\n"
    "2 when one is not (\"error: FILE:LINE: what is wrong\" on stderr).\n";

std::string join_counts(const std::map<std::string, int>& m) {
  std::string s;
  for (const auto& [k, v] : m) s += (s.empty() ? "" : ", ") + k + " " + std::to_string(v);
  return s.empty() ? "none" : s;
}

}  // namespace

int cmd_validate(const Args& args) {
  std::vector<std::string> files;
  const auto stop = parse_or_exit(
      [&] {
        OptionSet set("validate");
        set.app().add_option("FILE", files)->required();
        set.parse(args);
      },
      kHelp);
  if (stop) return *stop;
  int rc = 0;
  for (const std::string& file : files) {
    try {
      Scenario sc = read_commonroad_file(file);
      RoadNetwork net(sc);
      sc.warnings.insert(sc.warnings.end(), net.warnings().begin(), net.warnings().end());
      std::map<std::string, int> lanelet_types, obstacle_types;
      for (const Lanelet& l : sc.lanelets) {
        if (l.types.empty()) ++lanelet_types["(no type)"];
        for (LaneletType t : l.types) ++lanelet_types[to_string(t)];
      }
      for (const Obstacle& o : sc.obstacles) ++obstacle_types[std::string(to_string(o.role)) + " " + to_string(o.type)];
      std::printf("%s\n", file.c_str());
      std::printf("  format %s, benchmark %s, dt %.3g s, %d time steps\n",
                  sc.version.empty() ? "?" : sc.version.c_str(), sc.benchmark_id.c_str(), sc.dt_s, sc.last_step() + 1);
      std::printf("  lanelets %zu: %s\n", sc.lanelets.size(), join_counts(lanelet_types).c_str());
      std::printf("  traffic signs %zu, traffic lights %zu, intersections %zu\n", sc.traffic_signs.size(),
                  sc.traffic_lights.size(), sc.intersections.size());
      std::printf("  obstacles %zu: %s\n", sc.obstacles.size(), join_counts(obstacle_types).c_str());
      if (!sc.phantoms.empty())
        std::printf("  phantom obstacles %zu (occupancy sets; not replayed)\n", sc.phantoms.size());
      std::printf("  planning problems %zu\n", sc.planning_problems.size());
      for (const PlanningProblem& pp : sc.planning_problems) {
        std::string route;
        try {
          Route r = plan_route(net, pp, file);
          route = std::to_string(r.lanes.size()) + " lanelets, " +
                  std::to_string(static_cast<int>(r.reference.length())) + " m" +
                  (r.reaches_goal ? "" : " (goal has no position: straightest chain)");
        } catch (const InputError& e) {
          route = std::string("none (") + e.what() + ")";
          sc.warnings.push_back(e.what());
        }
        std::printf("    %lld: %zu goal state(s), route %s\n", static_cast<long long>(pp.id), pp.goal_states.size(),
                    route.c_str());
      }
      std::printf("  warnings %zu\n", sc.warnings.size());
      for (const std::string& w : sc.warnings) std::printf("    warning: %s\n", w.c_str());
    } catch (const InputError& e) {
      print_error(e.what());
      rc = kExitBadInput;
    }
  }
  return rc;
}

}  // namespace umbra::cli
