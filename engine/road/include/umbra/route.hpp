// Routes through the road network: the lanelet sequence a planning problem
// drives and its reference path Γ.
#pragma once

#include <string>
#include <vector>

#include "umbra/curvilinear_frame.hpp"
#include "umbra/road_network.hpp"
#include "umbra/scenario.hpp"

namespace umbra {

// A route for a planning problem: the lanelet sequence and the reference path
// Γ as one smooth frame.
struct Route {
  std::vector<int> lanes;      // lane indices, start to goal
  CurvilinearFrame reference;  // smooth, along the route's centre lines
  bool reaches_goal = false;   // false when the goal has no position
};

// Throws InputError when the initial state lies on no lanelet or no route
// reaches the goal.
Route plan_route(const RoadNetwork& net, const PlanningProblem& problem, const std::string& file = "");

// The successor that continues a lane's end heading most nearly (the first
// of equals, in index order); -1 for a lane without successors. What hidden
// and added road users follow past a lanelet's end.
int straightest_successor(const RoadNetwork& net, int lane);
// Straightest successor chain from a lane, up to max_length_m.
std::vector<int> straightest_chain(const RoadNetwork& net, int start, double max_length_m);
// One smooth frame through a lane sequence (successors or same-direction
// neighbours), starting at s_start on the first lane.
CurvilinearFrame reference_path(const RoadNetwork& net, const std::vector<int>& lanes);

}  // namespace umbra
