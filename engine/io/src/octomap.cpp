#include "umbra/octomap.hpp"

#include <cmath>
#include <fstream>

#include <octomap/OcTree.h>

#include "octree_band.hpp"
#include "umbra/error.hpp"

namespace umbra {

std::vector<std::array<Vec2, 2>> octomap_segments(const std::string& path, double sensor_height_m, double band_m) {
  octomap::OcTree tree(0.1);
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) throw InputError(path, 0, "cannot open OctoMap file");
  }
  if (!tree.readBinary(path)) throw InputError(path, 0, "not a readable OctoMap binary (.bt) file");
  std::vector<std::array<Vec2, 2>> segs;
  io_detail::for_each_band_leaf(tree, sensor_height_m, band_m, [&](double x, double y, double h) {
    const Vec2 q[4] = {{x - h, y - h}, {x + h, y - h}, {x + h, y + h}, {x - h, y + h}};
    for (int k = 0; k < 4; ++k) segs.push_back({q[k], q[(k + 1) % 4]});
  });
  return segs;
}

}  // namespace umbra
