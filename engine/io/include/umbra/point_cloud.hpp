// Static occluders from point clouds (io component, liboctomap): PCD files
// read without PCL, points voxelised into an OctoMap, the voxels within the
// height band as segments. docs/inputs.md, "Point clouds".
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "umbra/scenario.hpp"

namespace umbra {

// Limits of what the reader accepts (InputError beyond): points (x, y, z as
// doubles: 400 MB at the limit) and the file's bytes.
inline constexpr std::size_t kMaxPointCloudPoints = std::size_t{1} << 24;
inline constexpr std::size_t kMaxPointCloudBytes = std::size_t{1} << 30;

struct PointCloudOptions {
  // Voxel edge of the OctoMap the points are inserted into (m); the cloud's
  // horizontal extent must stay within 65,534 voxels (the OctoMap's key
  // range: 6.5 km at 0.1 m).
  double resolution_m = 0.1;
  // The same band as OctoMap occluders (EngineConfig's defaults): voxels
  // whose vertical extent comes within band_m of the sensor height occlude.
  double sensor_height_m = 1.5;
  double band_m = 1.0;
};

// Points as N x 3 doubles (x, y, z, world frame, m), row after row.
struct PointCloud {
  std::vector<double> xyz;
  std::size_t size() const { return xyz.size() / 3; }
};

// Reads a PCD file (header VERSION, FIELDS, SIZE, TYPE, COUNT, WIDTH,
// HEIGHT, VIEWPOINT, POINTS, DATA; '#' comment lines). DATA ascii or binary
// (little-endian, as PCL writes); binary_compressed is rejected. Fields x, y,
// z must be F 4 or F 8 with COUNT 1; other fields are skipped. Points with a
// coordinate that is not finite (PCL's "no return" in organised clouds) are
// dropped. VIEWPOINT is read and ignored (PCL does not apply it to the
// points either). Throws InputError naming the file and the place (header
// or data line, byte offset of binary data): an unknown or missing header
// key, counts that disagree, a missing x/y/z, truncated data, more than
// kMaxPointCloudPoints points or kMaxPointCloudBytes bytes.
PointCloud read_point_cloud(const std::string& pcd_path);
// The same from bytes in memory, `name` standing for the file in messages.
PointCloud point_cloud_from_memory(const std::string& bytes, const std::string& name);

// The occluder segments of `xyz` (N x 3 doubles, as PointCloud::xyz): every
// point within band_m + resolution_m of the sensor height is inserted as an
// occupied voxel (no ray insertion: a free ray would only clear voxels,
// never add occluders, and costs a ray per point); points outside could not
// pass the band test and are not inserted. The footprints of the occupied
// voxels within the band (the same test as octomap_segments) are merged and
// their outer boundary is returned as maximal straight runs, world frame.
// Deterministic. Throws InputError ("point cloud") for more than
// kMaxPointCloudPoints points, a size that is not a multiple of 3 or an
// extent beyond the OctoMap's key range; std::invalid_argument for options
// that are not positive / finite. O(N log N).
std::vector<std::array<Vec2, 2>> point_cloud_segments(std::span<const double> xyz, const PointCloudOptions& options);

// read_point_cloud() + point_cloud_segments(); errors name the file.
std::vector<std::array<Vec2, 2>> point_cloud_file_segments(const std::string& pcd_path,
                                                           const PointCloudOptions& options = {});

}  // namespace umbra
