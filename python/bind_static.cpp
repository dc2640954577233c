// Static occluders: occupancy grids (map_server YAML + PGM, or int8 arrays
// in nav_msgs/OccupancyGrid order) and point clouds (PCD files, N x 3
// arrays) as (N, 2, 2) segment arrays for Engine.set_static_segments
// (umbra/occupancy_grid.hpp, umbra/point_cloud.hpp).
#include <pybind11/stl.h>

#include <string>
#include <vector>

#include "bindings.hpp"
#include "convert.hpp"
#include "umbra/occupancy_grid.hpp"
#include "umbra/occupancy_segments.hpp"
#include "umbra/point_cloud.hpp"

namespace umbra {
namespace py_binding {
namespace {

using Int8Array = py::array_t<std::int8_t, py::array::c_style | py::array::forcecast>;

Array segments_array(const std::vector<std::array<Vec2, 2>>& segs) {
  Array a({static_cast<py::ssize_t>(segs.size()), py::ssize_t{2}, py::ssize_t{2}});
  auto w = a.mutable_unchecked<3>();
  for (std::size_t k = 0; k < segs.size(); ++k)
    for (int e = 0; e < 2; ++e) {
      w(static_cast<py::ssize_t>(k), e, 0) = segs[k][static_cast<std::size_t>(e)].x();
      w(static_cast<py::ssize_t>(k), e, 1) = segs[k][static_cast<std::size_t>(e)].y();
    }
  return a;
}

std::vector<std::array<Vec2, 2>> occupancy_segments_of(const Int8Array& cells, double resolution,
                                                       const py::sequence& origin, double yaw, int threshold) {
  const GridCells g = grid_cells_of(cells);
  return occupancy_grid_segments(g.cells, g.width, g.height, resolution, vec2_of(origin, "origin"), yaw, threshold);
}

py::dict grid_dict(const OccupancyGridMap& g) {
  Int8Array cells({static_cast<py::ssize_t>(g.height), static_cast<py::ssize_t>(g.width)});
  std::copy(g.cells.begin(), g.cells.end(), cells.mutable_data());
  py::dict d;
  d["cells"] = cells;
  d["resolution"] = g.resolution_m;
  d["origin"] = py::make_tuple(g.origin.x(), g.origin.y());
  d["yaw"] = g.yaw_rad;
  d["threshold"] = g.occupied_threshold;
  d["image"] = g.image;
  return d;
}

PointCloudOptions cloud_options(double resolution, double sensor_height, double band) {
  PointCloudOptions o;
  o.resolution_m = resolution;
  o.sensor_height_m = sensor_height;
  o.band_m = band;
  return o;
}

Array cloud_segments(const Array& points, double resolution, double sensor_height, double band) {
  if (points.ndim() != 2 || points.shape(1) != 3) throw std::invalid_argument("points must be an N x 3 array");
  const std::span<const double> xyz(points.data(), static_cast<std::size_t>(points.size()));
  return segments_array(point_cloud_segments(xyz, cloud_options(resolution, sensor_height, band)));
}

Array cloud_array(const PointCloud& pc) {
  Array a({static_cast<py::ssize_t>(pc.size()), py::ssize_t{3}});
  std::copy(pc.xyz.begin(), pc.xyz.end(), a.mutable_data());
  return a;
}

}  // namespace

std::vector<std::array<Vec2, 2>> segments_of(const Array& a) {
  if (a.size() == 0) return {};
  if (a.ndim() != 3 || a.shape(1) != 2 || a.shape(2) != 2)
    throw std::invalid_argument("segments must be an (N, 2, 2) array or a list of ((x0, y0), (x1, y1))");
  auto r = a.unchecked<3>();
  std::vector<std::array<Vec2, 2>> out(static_cast<std::size_t>(a.shape(0)));
  for (py::ssize_t k = 0; k < a.shape(0); ++k)
    out[static_cast<std::size_t>(k)] = {Vec2(r(k, 0, 0), r(k, 0, 1)), Vec2(r(k, 1, 0), r(k, 1, 1))};
  return out;
}

Vec2 vec2_of(const py::sequence& s, const char* what) {
  if (s.size() != 2) throw std::invalid_argument(std::string(what) + " must be (x, y)");
  return Vec2(s[0].cast<double>(), s[1].cast<double>());
}

GridCells grid_cells_of(const Int8Array& a) {
  if (a.ndim() != 2) throw std::invalid_argument("cells must be a 2-D int8 array (rows x columns, row 0 the bottom)");
  const auto h = a.shape(0), w = a.shape(1);
  if (h > kMaxOccupancyGridCells || w > kMaxOccupancyGridCells)
    throw std::invalid_argument("cells: more rows or columns than kMaxOccupancyGridCells");
  return {std::span<const std::int8_t>(a.data(), static_cast<std::size_t>(a.size())), static_cast<int>(w),
          static_cast<int>(h)};
}

void bind_static(py::module_& m) {
  m.def(
      "occupancy_grid_segments",
      [](const Int8Array& cells, double resolution, const py::sequence& origin, double yaw, int threshold) {
        return segments_array(occupancy_segments_of(cells, resolution, origin, yaw, threshold));
      },
      py::arg("cells"), py::arg("resolution"), py::arg("origin") = py::make_tuple(0.0, 0.0), py::arg("yaw") = 0.0,
      py::arg("threshold") = 65,
      "Boundary of the occupied cells of an int8 grid (rows x columns, nav_msgs/OccupancyGrid order: row 0 the "
      "BOTTOM, values 0..100, -1 unknown, counted free; occupied when >= threshold) as an (N, 2, 2) array of "
      "world segments, merged into maximal straight runs; origin: the lower-left corner (m), yaw (rad) about it");
  m.def(
      "read_occupancy_grid", [](const std::string& path) { return grid_dict(read_occupancy_grid(path)); },
      py::arg("path"),
      "A map_server YAML and its PGM image: dict with cells (int8 rows x columns, row 0 the bottom), resolution, "
      "origin (x, y), yaw, threshold (cells >= it are occupied), image (the path read). Raises InputError");
  m.def(
      "occupancy_grid_file_segments",
      [](const std::string& path) { return segments_array(occupancy_grid_file_segments(path)); }, py::arg("path"),
      "read_occupancy_grid + occupancy_grid_segments: the map's occluder segments, (N, 2, 2). Raises InputError");
  m.def(
      "read_point_cloud", [](const std::string& path) { return cloud_array(read_point_cloud(path)); }, py::arg("path"),
      "A PCD file (DATA ascii or binary; x, y, z as F 4 or F 8) as an N x 3 array; points that are not finite are "
      "dropped. Raises InputError");
  m.def("point_cloud_segments", &cloud_segments, py::arg("points"), py::arg("resolution") = 0.1,
        py::arg("sensor_height") = 1.5, py::arg("band") = 1.0,
        "N x 3 points as occupied OctoMap voxels of `resolution` m; the footprint boundary of those within `band` "
        "m of `sensor_height` (as OctoMap occluders) as an (N, 2, 2) array of world segments");
  m.def(
      "point_cloud_file_segments",
      [](const std::string& path, double resolution, double sensor_height, double band) {
        return segments_array(point_cloud_file_segments(path, cloud_options(resolution, sensor_height, band)));
      },
      py::arg("path"), py::arg("resolution") = 0.1, py::arg("sensor_height") = 1.5, py::arg("band") = 1.0,
      "read_point_cloud + point_cloud_segments. Raises InputError");
}

}  // namespace py_binding
}  // namespace umbra
