// Reading Lanelet2 maps (.osm, OSM XML as JOSM and Autoware write it) without
// ROS or the Lanelet2 library: lanelets into the plain Scenario (so the road
// network, lane frames and grids work unchanged) and buildings, walls and
// fences as static occluder segments. Lenient where the meaning is clear (a
// warning "FILE:LINE: what" in Scenario::warnings), InputError where it is not.
// Tag mapping, connectivity rules and projections: docs/inputs.md.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "umbra/commonroad.hpp"  // ReaderLimits
#include "umbra/scenario.hpp"

namespace umbra {

struct Lanelet2Options {
  // How node coordinates become metres (x east, y north):
  //   Auto   local_x/local_y tags when every node of every lanelet bound has
  //          both (Autoware maps); otherwise Local.
  //   Local  transverse Mercator on WGS84 around the origin (PROJ tmerc,
  //          scale 1): the origin is (0, 0).
  //   Utm    UTM on WGS84 (PROJ utm), zone `utm_zone` or the origin's zone;
  //          south of the equator the southern variant.
  enum class Projection { Auto, Local, Utm };
  Projection projection = Projection::Auto;
  // The projection's origin (latitude, longitude in degrees); when absent,
  // the first <node> of the file.
  std::optional<std::pair<double, double>> origin_latlon_deg;
  // UTM zone 1..60; when absent, from the origin's longitude.
  std::optional<int> utm_zone;
  // Bound ends closer than this count as one point when two lanelets share
  // no node there (the fallback for successors). In [0, 10] m, else
  // std::invalid_argument.
  double coincident_tolerance_m = 0.01;
};

// A segment of a static occluder (world frame, metres), as
// OcclusionModel::set_static_segments takes it.
using OccluderSegment = std::array<Vec2, 2>;

struct Lanelet2Map {
  // lanelets only: no obstacles, no planning problem; dt_s 0.1, version
  // "lanelet2", file the path (or name) given.
  Scenario scenario;
  // Consecutive node pairs of the ways that occlude: multipolygon relations
  // with subtype=building or a building tag (outer and inner members), and
  // ways with type wall, fence or building, subtype=building, a building tag,
  // or type=obstacle. A closed area (area=yes) is closed if its last node is
  // not its first.
  std::vector<OccluderSegment> occluder_segments;
};

// Reads a Lanelet2 map. Throws InputError "FILE:LINE: what" for malformed
// XML, a root that is not <osm>, a non-numeric or out-of-range coordinate, a
// lanelet without a left or right way, a reference to a missing way or node,
// a bound with fewer than 2 points, and files beyond limits.max_file_bytes
// (every count is bounded by the file size); std::invalid_argument for
// options out of range (origin, zone: InputError naming the file). O(n log n)
// in the elements.
Lanelet2Map read_lanelet2_file(const std::string& path, const Lanelet2Options& opt = {},
                               const ReaderLimits& limits = {});
// `name` is used in messages in place of a file path.
Lanelet2Map read_lanelet2_string(std::string_view xml, const std::string& name, const Lanelet2Options& opt = {},
                                 const ReaderLimits& limits = {});

}  // namespace umbra
