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
  bool reaches_goal = false;   // false when the goal has no position or no route reaches it
  std::string warning;         // "FILE:LINE: ..." when no route reaches the goal (empty otherwise)
};

// Tries every drivable lanelet under the initial state (those agreeing best
// with its heading first; within 5 m of a centre line when none holds it)
// and routes over successors and same-direction lane changes to the goal's
// lanelets (given, or holding a point of its shapes). When no start reaches
// the goal, the route is the straightest chain from the best start, with a
// warning. Throws InputError when the initial state lies on no lanelet.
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
