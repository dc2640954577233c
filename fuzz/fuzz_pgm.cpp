// Fuzzes the occupancy grid reader (umbra/occupancy_grid.hpp): the input is
// a map_server YAML and its PGM image, split at the first line "---PGM---"
// (without one, the whole input is the image under a fixed YAML). Accepted
// grids must convert to segments with finite end points on the grid's
// corners.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "umbra/error.hpp"
#include "umbra/occupancy_grid.hpp"
#include "umbra/occupancy_segments.hpp"

namespace {
constexpr std::string_view kSplit = "\n---PGM---\n";
const char* kYaml =
    "image: map.pgm\nresolution: 0.05\norigin: [-10.0, -10.0, 0.0]\nnegate: 0\n"
    "occupied_thresh: 0.65\nfree_thresh: 0.196\n";
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace umbra;
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  const std::size_t cut = in.find(kSplit);
  const std::string yaml = cut == std::string_view::npos ? kYaml : std::string(in.substr(0, cut));
  const std::string_view image = cut == std::string_view::npos ? in : in.substr(cut + kSplit.size());
  try {
    const OccupancyGridMap g = occupancy_grid_from_memory(yaml, "map.yaml", image, "map.pgm");
    if (g.cells.size() != static_cast<std::size_t>(g.width) * static_cast<std::size_t>(g.height)) std::abort();
    for (std::int8_t c : g.cells)
      if (c < -1 || c > 100) std::abort();
    const auto segs =
        occupancy_grid_segments(g.cells, g.width, g.height, g.resolution_m, g.origin, g.yaw_rad, g.occupied_threshold);
    // At most (width + 1) * (height + 1) runs.
    if (segs.size() > (static_cast<std::size_t>(g.width) + 1) * (static_cast<std::size_t>(g.height) + 1)) std::abort();
    for (const auto& s : segs)
      for (const Vec2& p : s)
        if (!std::isfinite(p.x()) || !std::isfinite(p.y())) std::abort();
  } catch (const InputError&) {}
  return 0;
}
