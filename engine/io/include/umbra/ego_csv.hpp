// The ego's motion from a CSV file (io component): a header naming
// step,x,y,orientation,velocity (any order, more columns allowed), one row
// per step (vehicle centre, radians, m/s).
#pragma once

#include <istream>
#include <string>

#include "umbra/ego_path.hpp"

namespace umbra {

// Throws InputError with file and line.
EgoPath read_ego_csv(const std::string& path);
// The same from a stream; `name` is used in messages in place of a path.
EgoPath read_ego_csv(std::istream& in, const std::string& name);

}  // namespace umbra
