// Internal to engine/io: the occupied OctoMap leaves that occlude a sensor at
// a height, shared by OctoMap files (octomap.cpp) and point clouds
// (point_cloud.cpp).
#pragma once

#include <cmath>

#include <octomap/OcTree.h>

namespace umbra::io_detail {

// Calls f(x, y, half_size_m) for every occupied leaf whose vertical extent
// comes within band_m of sensor_height_m (its centre within band_m + half
// its size), in the tree's iteration order (deterministic for one tree).
template <class F>
void for_each_band_leaf(const octomap::OcTree& tree, double sensor_height_m, double band_m, F&& f) {
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    const double h = it.getSize() / 2.0;
    if (std::abs(it.getZ() - sensor_height_m) > band_m + h) continue;
    f(it.getX(), it.getY(), h);
  }
}

}  // namespace umbra::io_detail
