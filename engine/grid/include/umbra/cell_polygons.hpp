// The grid's visible cells as polygons, for comparing against polygon
// models (umbra compare's IoU).
#pragma once

#include <vector>

#include "umbra/grid_occlusion.hpp"

namespace umbra {

// World-frame polygons whose union is the visible cell area of the last
// step: per lanelet row, each run of consecutive visible cells is one
// quadrilateral (cells of a row share their two rungs), and runs with the
// same columns in consecutive rows merge into one polygon along the
// lanelet. O(cells); allocates.
std::vector<std::vector<Vec2>> visible_cell_polygons(const GridOcclusion& eng);
// The same for the occluded cells of the last step.
std::vector<std::vector<Vec2>> occluded_cell_polygons(const GridOcclusion& eng);

}  // namespace umbra
