// Boundary of the occupied region of a row-major raster, as maximal straight
// runs of cell edges. Static occluders from occupancy grids
// (umbra/occupancy_segments.hpp): only the edges between an occupied and a
// free cell (or the raster's border) can cast a shadow, and a straight wall
// of n cells is 4 runs, not 4n edges.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace umbra::kernels {

// A run of unit cell edges in raster corner coordinates: from (x0, y0) to
// (x1, y1), with x the column and y the row of the array (corner (c, r) is
// the corner of cell (c, r) nearest the array's start). Either x0 == x1
// (along a column line) or y0 == y1 (along a row line).
struct EdgeRun {
  std::int32_t x0, y0, x1, y1;
};

// The boundary runs of `occupied` (width * height bytes, row-major; non-zero
// is occupied; outside the raster counts as free). Writes the first
// out.size() runs to `out` and returns how many there are, so a caller can
// count with an empty span and then fill: the count is at most
// (width + 1) * (height + 1). Runs are maximal: a run stops where the edge
// line stops separating occupied from free (it continues where the occupied
// side switches, since a shadow does not depend on the side). Order: row
// lines top to bottom of the array, then column lines left to right.
// O(width * height); no allocation.
std::size_t boundary_runs(std::span<const std::uint8_t> occupied, int width, int height, std::span<EdgeRun> out);

}  // namespace umbra::kernels
