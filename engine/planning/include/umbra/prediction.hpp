// Lane-following prediction of a visible road user: it keeps its speed and
// its lateral offset and follows the lanelet it drives on, then each of its
// successor branches (one forecast per branch, the straightest first). A
// straight line at constant velocity misses every turn, so a car turning
// into the ego's lane looked harmless until it was there.
//
// Complexity: O(lanes at the position + B x K x L) per obstacle, with B
// branches, K steps and L lanes per branch (at most kMaxBranchLanes).
// Preconditions: speed_mps >= 0, steps >= 1, dt_s > 0.
#pragma once

#include <array>
#include <span>

#include "umbra/geometry.hpp"
#include "umbra/planner.hpp"
#include "umbra/road_network.hpp"

namespace umbra {

struct LanePredictionConfig {
  // false: every visible obstacle moves along a straight line at constant
  // velocity (umbra before lane-following predictions).
  bool follow_lanes = true;
  // A road user follows a lanelet whose direction at its position is within
  // this of its heading (rad); none within: a straight line.
  double max_heading_error_rad = 0.6;
  // At most this many successor branches per obstacle (each one forecast;
  // at most kMaxPredictionBranches).
  int max_branches = 3;
};

inline constexpr int kMaxPredictionBranches = 8;

// The most lanelets one branch passes through (a horizon's travel through
// short lanelets; beyond, the branch continues straight).
inline constexpr int kMaxBranchLanes = 16;

// One way along the lane graph: lanes[0..count) from (s0_m, d_m) on lanes[0].
struct LaneBranch {
  std::array<int, kMaxBranchLanes> lanes{};
  int count = 0;
  double s0_m = 0, d_m = 0;
};

// The branches a road user at `p` heading `heading_rad` may follow for
// `distance_m` (drivable lanelets only; pedestrians keep straight lines: the
// caller decides). Returns how many were written to `out` (0: no lanelet
// fits its heading).
// `q` holds the lane query's buffers (no allocation once grown).
int lane_branches(const RoadNetwork& net, const Vec2& p, double heading_rad, double distance_m,
                  const LanePredictionConfig& cfg, std::span<LaneBranch> out, RoadNetwork::LaneQuery& q);

// The pose `dist_m` along branch `b` (beyond its last lane: straight on).
void branch_pose(const RoadNetwork& net, const LaneBranch& b, double dist_m, Vec2& centre, double& heading_rad);

// Fills f.centre/f.heading_rad with `steps` poses of branch `b` at
// speed_mps every dt_s, `offset` added to each centre (a polygon's box
// centre). Reuses f's storage.
void predict_along_branch(const RoadNetwork& net, const LaneBranch& b, double speed_mps, double dt_s, int steps,
                          const Vec2& offset, ObstacleForecast& f);

}  // namespace umbra
