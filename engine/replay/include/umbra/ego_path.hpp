// The ego's motion in a replay: given per step (a recorded path, a CSV) or
// along the planning problem's route, and what the safety assessment needs
// of it (its reference path Γ, its own future as a trajectory).
#pragma once

#include <vector>

#include "umbra/curvilinear_frame.hpp"
#include "umbra/occlusion_model.hpp"
#include "umbra/risk.hpp"
#include "umbra/road_network.hpp"
#include "umbra/scenario.hpp"

namespace umbra {

struct EgoPath {
  std::vector<int> steps;  // scenario time step of each state
  std::vector<EgoState> states;
  std::vector<Vec2> route;  // reference path, for drawing
};

// Along the first planning problem's route at its initial speed (>= 1 m/s),
// for the scenario's duration or until the route ends (a scenario without a
// duration, such as a map: until the route ends, at most 10,000 steps).
// Throws InputError.
EgoPath ego_along_route(const Scenario& sc, const RoadNetwork& net);

// Rows k .. k+steps-1 of the ego path (the last state repeated past its end)
// as trajectory 0 of `batch` (resized once to 1 x steps).
void ego_path_batch(const EgoPath& ego, int k, int steps, TrajectoryBatch& batch);

// The reference path Γ and the lanes the ego follows: the planning problem's
// route (from_route), or the ego path itself with the lanelets it drives on
// in its direction. A path without length gives an empty frame (no phantoms).
struct ReferencePath {
  CurvilinearFrame frame;
  std::vector<int> lanes;
};
ReferencePath ego_reference(const Scenario& sc, const RoadNetwork& net, const EgoPath& ego, bool from_route);

}  // namespace umbra
