// What `umbra run` and `umbra drive` show of the safety assessment: the ego's
// own future path as a one-trajectory batch, and phantoms, tracked obstacles
// and their predictions as picture layers.
#pragma once

#include "run_io.hpp"
#include "umbra/safety.hpp"

namespace umbra::cli {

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

// A rectangle's corners (centre, heading, length, width), counter-clockwise.
std::vector<Vec2> box_outline(const Vec2& c, double heading_rad, double length_m, double width_m);

#ifdef UMBRA_HAVE_RENDER
// Every agent of the last update with the mean path of each prediction.
void add_safety_layers(render::FrameScene& f, const SafetyModule& safety);
#endif

}  // namespace umbra::cli
