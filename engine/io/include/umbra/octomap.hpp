// Static occluders from an OctoMap (io component, liboctomap).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "umbra/scenario.hpp"

namespace umbra {

// Occupied leaves of a .bt file within `band_m` of the sensor height, as the
// four edges of each leaf's footprint (world frame), for
// OcclusionModel::set_static_segments. Throws InputError.
std::vector<std::array<Vec2, 2>> octomap_segments(const std::string& path, double sensor_height_m, double band_m);

}  // namespace umbra
