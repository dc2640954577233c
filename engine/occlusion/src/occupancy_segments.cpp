#include "umbra/occupancy_segments.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "umbra/kernels/boundary.hpp"

namespace umbra {
namespace {

void check_grid(std::size_t n, int width, int height, double resolution_m, Vec2 origin, double yaw_rad,
                int occupied_threshold) {
  if (width <= 0 || height <= 0)
    throw std::invalid_argument("occupancy grid: width and height must be positive, got " + std::to_string(width) +
                                " x " + std::to_string(height));
  const std::int64_t count = std::int64_t{width} * std::int64_t{height};
  if (count > kMaxOccupancyGridCells)
    throw std::invalid_argument("occupancy grid: " + std::to_string(count) + " cells, more than the limit " +
                                std::to_string(kMaxOccupancyGridCells));
  if (static_cast<std::uint64_t>(count) != n)
    throw std::invalid_argument("occupancy grid: " + std::to_string(n) + " values for " + std::to_string(width) +
                                " x " + std::to_string(height) + " cells");
  if (!(resolution_m > 0) || !std::isfinite(resolution_m))
    throw std::invalid_argument("occupancy grid: the resolution must be a positive number of metres");
  if (!std::isfinite(origin.x()) || !std::isfinite(origin.y()) || !std::isfinite(yaw_rad))
    throw std::invalid_argument("occupancy grid: origin and yaw must be finite");
  if (occupied_threshold < 1 || occupied_threshold > 100)
    throw std::invalid_argument("occupancy grid: the occupied threshold must lie in 1..100, got " +
                                std::to_string(occupied_threshold));
}

}  // namespace

std::vector<std::array<Vec2, 2>> occupancy_grid_segments(std::span<const std::int8_t> cells, int width, int height,
                                                         double resolution_m, Vec2 origin, double yaw_rad,
                                                         int occupied_threshold) {
  check_grid(cells.size(), width, height, resolution_m, origin, yaw_rad, occupied_threshold);
  std::vector<std::uint8_t> occ(cells.size());
  for (std::size_t k = 0; k < cells.size(); ++k) occ[k] = cells[k] >= occupied_threshold;
  const std::size_t n = kernels::boundary_runs(occ, width, height, {});
  std::vector<kernels::EdgeRun> runs(n);
  kernels::boundary_runs(occ, width, height, runs);
  // Corner (x, y) of the array is grid corner (i, j) = (x, y): row 0 of the
  // array is the grid's bottom row, so no flip here.
  const double c = std::cos(yaw_rad) * resolution_m, s = std::sin(yaw_rad) * resolution_m;
  auto world = [&](std::int32_t i, std::int32_t j) {
    return Vec2(origin.x() + c * i - s * j, origin.y() + s * i + c * j);
  };
  std::vector<std::array<Vec2, 2>> out;
  out.reserve(n);
  for (const kernels::EdgeRun& r : runs) out.push_back({world(r.x0, r.y0), world(r.x1, r.y1)});
  return out;
}

}  // namespace umbra
