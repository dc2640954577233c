// Fuzzes the PCD reader (umbra/point_cloud.hpp) and, for clouds it accepts,
// the conversion to segments at a coarse voxel size (so a cloud of scattered
// points stays quick to voxelise).
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "umbra/error.hpp"
#include "umbra/point_cloud.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace umbra;
  const std::string in(reinterpret_cast<const char*>(data), size);
  try {
    const PointCloud pc = point_cloud_from_memory(in, "cloud.pcd");
    if (pc.xyz.size() % 3 != 0) std::abort();
    for (double v : pc.xyz)
      if (!std::isfinite(v)) std::abort();
    PointCloudOptions o;
    o.resolution_m = 1.0;
    const auto segs = point_cloud_segments(pc.xyz, o);
    for (const auto& s : segs)
      for (const Vec2& p : s)
        if (!std::isfinite(p.x()) || !std::isfinite(p.y())) std::abort();
  } catch (const InputError&) {}
  return 0;
}
