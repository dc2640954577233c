// PCD files (without PCL) and point clouds as occluders through an OctoMap.
#include "umbra/point_cloud.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string_view>

#include <octomap/OcTree.h>

#include "octree_band.hpp"
#include "read_bounded.hpp"
#include "umbra/error.hpp"

namespace umbra {
namespace {

// Bounds on the header, so a hostile one cannot make the reader allocate:
// fields per point, values per field, bytes per point.
constexpr std::size_t kMaxPcdFields = 256;
constexpr long kMaxPcdCount = 1 << 16;
constexpr std::size_t kMaxPcdPointBytes = 1 << 20;

struct PcdField {
  std::string name;
  int size = 4;
  char type = 'F';
  long count = 1;
};

struct PcdHeader {
  std::vector<PcdField> fields;
  long width = -1, height = 1, points = -1;
  std::string data;
  int line = 0;               // of the DATA line
  std::size_t data_pos = 0;   // first byte after it
  int xyz[3] = {-1, -1, -1};  // field indices
};

std::vector<std::string_view> tokens(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r')) ++i;
    const std::size_t j = i;
    while (i < s.size() && s[i] != ' ' && s[i] != '\t' && s[i] != '\r') ++i;
    if (i > j) out.push_back(s.substr(j, i - j));
  }
  return out;
}

long integer(std::string_view t, const std::string& file, int line, const std::string& key) {
  long v = 0;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
  if (r.ec != std::errc() || r.ptr != t.data() + t.size() || v < 0)
    throw InputError(file, line, key + ": '" + std::string(t) + "' is not a non-negative integer");
  return v;
}

// One header line's values (after the key) into the header.
void header_line(const std::string& key, const std::vector<std::string_view>& v, PcdHeader& h, const std::string& file,
                 int line) {
  const std::size_t n = v.size() - 1;
  auto per_field = [&] {
    if (h.fields.empty()) throw InputError(file, line, key + " before FIELDS");
    if (n != h.fields.size())
      throw InputError(
          file, line, key + " has " + std::to_string(n) + " values for " + std::to_string(h.fields.size()) + " fields");
  };
  if (key == "VERSION" || key == "VIEWPOINT") return;
  if (key == "FIELDS") {
    if (n == 0 || n > kMaxPcdFields) throw InputError(file, line, "FIELDS: 1 to 256 fields expected");
    h.fields.assign(n, {});
    for (std::size_t k = 0; k < n; ++k) h.fields[k].name = std::string(v[k + 1]);
  } else if (key == "SIZE") {
    per_field();
    for (std::size_t k = 0; k < n; ++k) {
      const long s = integer(v[k + 1], file, line, key);
      if (s != 1 && s != 2 && s != 4 && s != 8) throw InputError(file, line, "SIZE: 1, 2, 4 or 8 bytes expected");
      h.fields[k].size = static_cast<int>(s);
    }
  } else if (key == "TYPE") {
    per_field();
    for (std::size_t k = 0; k < n; ++k) {
      if (v[k + 1] != "F" && v[k + 1] != "I" && v[k + 1] != "U")
        throw InputError(file, line, "TYPE: F, I or U expected, not '" + std::string(v[k + 1]) + "'");
      h.fields[k].type = v[k + 1][0];
    }
  } else if (key == "COUNT") {
    per_field();
    for (std::size_t k = 0; k < n; ++k) {
      h.fields[k].count = integer(v[k + 1], file, line, key);
      if (h.fields[k].count < 1 || h.fields[k].count > kMaxPcdCount)
        throw InputError(file, line, "COUNT: 1 to 65536 values a field expected");
    }
  } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
    if (n != 1) throw InputError(file, line, key + ": one value expected");
    long& dst = key == "WIDTH" ? h.width : key == "HEIGHT" ? h.height : h.points;
    dst = integer(v[1], file, line, key);
  } else {
    throw InputError(file, line, "unknown PCD header key '" + key + "'");
  }
}

void check_header(PcdHeader& h, const std::string& file) {
  if (h.fields.empty()) throw InputError(file, h.line, "missing FIELDS");
  if (h.width < 0) throw InputError(file, h.line, "missing WIDTH");
  // Each bounded first, so that their product cannot overflow.
  const auto limit = static_cast<long>(kMaxPointCloudPoints);
  if (h.width > limit || h.height > limit || h.points > limit)
    throw InputError(file, h.line, "WIDTH, HEIGHT or POINTS is more than the limit " + std::to_string(limit));
  if (h.points < 0) h.points = h.width * h.height;
  if (h.width * h.height != h.points)
    throw InputError(
        file, h.line,
        "WIDTH x HEIGHT = " + std::to_string(h.width * h.height) + " but POINTS = " + std::to_string(h.points));
  if (static_cast<std::size_t>(h.points) > kMaxPointCloudPoints)
    throw InputError(file, h.line,
                     std::to_string(h.points) + " points, more than the limit " + std::to_string(kMaxPointCloudPoints));
  std::size_t step = 0;
  for (std::size_t k = 0; k < h.fields.size(); ++k) {
    const PcdField& f = h.fields[k];
    for (int a = 0; a < 3; ++a)
      if (f.name == std::string(1, static_cast<char>('x' + a))) h.xyz[a] = static_cast<int>(k);
    step += static_cast<std::size_t>(f.size) * static_cast<std::size_t>(f.count);
  }
  if (step > kMaxPcdPointBytes) throw InputError(file, h.line, "more than 1 MiB a point");
  for (int a = 0; a < 3; ++a) {
    const std::string name(1, static_cast<char>('x' + a));
    if (h.xyz[a] < 0) throw InputError(file, h.line, "no field '" + name + "' in FIELDS");
    const PcdField& f = h.fields[static_cast<std::size_t>(h.xyz[a])];
    if (f.type != 'F' || (f.size != 4 && f.size != 8) || f.count != 1)
      throw InputError(file, h.line, "field '" + name + "' must be TYPE F, SIZE 4 or 8, COUNT 1");
  }
  if (h.data == "binary_compressed")
    throw InputError(file, h.line, "DATA binary_compressed (LZF) is not read: save the cloud as binary or ascii");
  if (h.data != "ascii" && h.data != "binary")
    throw InputError(file, h.line, "DATA must be ascii or binary, not '" + h.data + "'");
}

PcdHeader parse_header(const std::string& b, const std::string& file) {
  PcdHeader h;
  std::size_t pos = 0;
  int line = 0;
  while (pos < b.size()) {
    const std::size_t nl = b.find('\n', pos);
    const std::size_t end = nl == std::string::npos ? b.size() : nl;
    const std::string_view text(b.data() + pos, end - pos);
    ++line;
    pos = nl == std::string::npos ? b.size() : nl + 1;
    const std::vector<std::string_view> v = tokens(text);
    if (v.empty() || v[0][0] == '#') continue;
    std::string key(v[0]);
    std::transform(key.begin(), key.end(), key.begin(), [](unsigned char c) { return std::toupper(c); });
    if (key == "DATA") {
      if (v.size() != 2) throw InputError(file, line, "DATA: ascii or binary expected");
      h.data = std::string(v[1]);
      h.line = line;
      h.data_pos = pos;
      check_header(h, file);
      return h;
    }
    header_line(key, v, h, file, line);
  }
  throw InputError(file, line, "not a PCD file: no DATA line in the header");
}

// Field offsets within a binary point.
std::vector<std::size_t> offsets(const PcdHeader& h) {
  std::vector<std::size_t> off;
  std::size_t o = 0;
  for (const PcdField& f : h.fields) {
    off.push_back(o);
    o += static_cast<std::size_t>(f.size) * static_cast<std::size_t>(f.count);
  }
  off.push_back(o);
  return off;
}

void add_point(PointCloud& pc, const double p[3]) {
  if (std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2])) pc.xyz.insert(pc.xyz.end(), p, p + 3);
}

// Binary: points packed, little-endian (x86 and ARM Linux, where PCL writes them).
void read_binary(const std::string& b, const PcdHeader& h, const std::string& file, PointCloud& pc) {
  const std::vector<std::size_t> off = offsets(h);
  const std::size_t step = off.back(), n = static_cast<std::size_t>(h.points);
  const std::size_t have = b.size() - h.data_pos;
  if (have / step < n)
    throw InputError(file, 0,
                     "byte " + std::to_string(h.data_pos + (have / step) * step) + ": truncated binary data, " +
                         std::to_string(have / step) + " of " + std::to_string(n) + " points");
  pc.xyz.reserve(3 * n);
  for (std::size_t k = 0; k < n; ++k) {
    const char* p = b.data() + h.data_pos + k * step;
    double q[3];
    for (int a = 0; a < 3; ++a) {
      const std::size_t f = static_cast<std::size_t>(h.xyz[a]);
      if (h.fields[f].size == 4) {
        float v;
        std::memcpy(&v, p + off[f], 4);
        q[a] = v;
      } else {
        std::memcpy(&q[a], p + off[f], 8);
      }
    }
    add_point(pc, q);
  }
}

// The index, within a point's values, of each field's first value.
std::vector<std::size_t> value_index(const PcdHeader& h) {
  std::vector<std::size_t> idx;
  std::size_t i = 0;
  for (const PcdField& f : h.fields) {
    idx.push_back(i);
    i += static_cast<std::size_t>(f.count);
  }
  idx.push_back(i);
  return idx;
}

// A field of SIZE 4 is a float, as in the binary layout, so an ASCII file
// and its binary twin read to the same points.
double ascii_value(std::string_view t, int size, const std::string& file, int line) {
  double v = 0;
  std::from_chars_result r;
  if (size == 4) {
    float f = 0;
    r = std::from_chars(t.data(), t.data() + t.size(), f);
    v = f;
  } else {
    r = std::from_chars(t.data(), t.data() + t.size(), v);
  }
  if (r.ec == std::errc::result_out_of_range) return NAN;  // dropped as not finite
  if (r.ec != std::errc() || r.ptr != t.data() + t.size())
    throw InputError(file, line, "'" + std::string(t) + "' is not a number");
  return v;
}

void read_ascii(const std::string& b, const PcdHeader& h, const std::string& file, PointCloud& pc) {
  const std::vector<std::size_t> idx = value_index(h);
  const std::size_t n = static_cast<std::size_t>(h.points);
  std::size_t pos = h.data_pos, k = 0;
  int line = h.line;
  while (pos < b.size()) {
    const std::size_t nl = b.find('\n', pos);
    const std::size_t end = nl == std::string::npos ? b.size() : nl;
    const std::vector<std::string_view> v = tokens(std::string_view(b.data() + pos, end - pos));
    ++line;
    pos = nl == std::string::npos ? b.size() : nl + 1;
    if (v.empty()) continue;
    if (k == n) throw InputError(file, line, "more data lines than POINTS = " + std::to_string(n));
    if (v.size() != idx.back())
      throw InputError(file, line, std::to_string(v.size()) + " values, the fields need " + std::to_string(idx.back()));
    double q[3];
    for (int a = 0; a < 3; ++a) {
      const auto f = static_cast<std::size_t>(h.xyz[a]);
      q[a] = ascii_value(v[idx[f]], h.fields[f].size, file, line);
    }
    add_point(pc, q);
    ++k;
  }
  if (k < n) throw InputError(file, line, "truncated: " + std::to_string(k) + " of " + std::to_string(n) + " points");
}

// The OctoMap's keys are 16 bits a coordinate: voxels -32768 .. 32767 around
// the tree's origin. One voxel of margin on each side.
constexpr double kKeyHalfRange = 32767.0;

void check_options(const PointCloudOptions& o) {
  if (!(o.resolution_m > 0) || !std::isfinite(o.resolution_m))
    throw std::invalid_argument("point cloud: resolution_m must be a positive number of metres");
  if (!std::isfinite(o.sensor_height_m) || !(o.band_m >= 0) || !std::isfinite(o.band_m))
    throw std::invalid_argument("point cloud: sensor_height_m must be finite and band_m finite and >= 0");
}

// Voxel (i, j) of the footprint plane, i and j in -32768 .. 32767, as one key.
std::uint32_t cell_key(long i, long j) {
  return (static_cast<std::uint32_t>(i + 32768) << 16) | static_cast<std::uint32_t>(j + 32768);
}

// Edges of the footprint cells that border a free cell, merged into runs on
// each line: `lines` holds (line << 32 | position) for unit edges along one
// axis; returns (line, first, one past last) runs.
std::vector<std::array<long, 3>> merge_runs(std::vector<std::uint64_t>& lines) {
  std::sort(lines.begin(), lines.end());
  std::vector<std::array<long, 3>> runs;
  for (std::size_t k = 0; k < lines.size();) {
    const long line = static_cast<long>(lines[k] >> 32), first = static_cast<long>(lines[k] & 0xFFFFFFFFu);
    long last = first;
    ++k;
    while (k < lines.size() && static_cast<long>(lines[k] >> 32) == line &&
           static_cast<long>(lines[k] & 0xFFFFFFFFu) == last + 1) {
      ++last;
      ++k;
    }
    runs.push_back({line, first, last + 1});
  }
  return runs;
}

// The boundary of a set of footprint cells (sorted, unique keys), world frame.
std::vector<std::array<Vec2, 2>> footprint_boundary(const std::vector<std::uint32_t>& cells, double res, Vec2 origin) {
  auto has = [&](long i, long j) {
    if (i < -32768 || i > 32767 || j < -32768 || j > 32767) return false;
    return std::binary_search(cells.begin(), cells.end(), cell_key(i, j));
  };
  std::vector<std::uint64_t> rows, cols;  // edges along x on row lines j; along y on column lines i
  for (std::uint32_t c : cells) {
    const long i = static_cast<long>(c >> 16) - 32768, j = static_cast<long>(c & 0xFFFFu) - 32768;
    auto code = [](long line, long pos) {
      return (static_cast<std::uint64_t>(line + 32768) << 32) | static_cast<std::uint64_t>(pos + 32768);
    };
    if (!has(i, j - 1)) rows.push_back(code(j, i));
    if (!has(i, j + 1)) rows.push_back(code(j + 1, i));
    if (!has(i - 1, j)) cols.push_back(code(i, j));
    if (!has(i + 1, j)) cols.push_back(code(i + 1, j));
  }
  auto world = [&](long i, long j) {
    return Vec2(origin.x() + static_cast<double>(i - 32768) * res, origin.y() + static_cast<double>(j - 32768) * res);
  };
  std::vector<std::array<Vec2, 2>> out;
  for (const auto& [line, a, b] : merge_runs(rows)) out.push_back({world(a, line), world(b, line)});
  for (const auto& [line, a, b] : merge_runs(cols)) out.push_back({world(line, a), world(line, b)});
  return out;
}

}  // namespace

std::vector<std::array<Vec2, 2>> point_cloud_segments(std::span<const double> xyz, const PointCloudOptions& options) {
  check_options(options);
  if (xyz.size() % 3 != 0) throw InputError("point cloud", 0, "the coordinates are not a multiple of 3");
  if (xyz.size() / 3 > kMaxPointCloudPoints)
    throw InputError(
        "point cloud", 0,
        std::to_string(xyz.size() / 3) + " points, more than the limit " + std::to_string(kMaxPointCloudPoints));
  const double res = options.resolution_m, reach = options.band_m + res;
  // The tree around the band's points' bounding box centre (on the voxel
  // lattice), so map coordinates far from 0 (UTM) fit the key range.
  double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
  auto in_band = [&](std::size_t k) {
    return std::isfinite(xyz[k]) && std::isfinite(xyz[k + 1]) &&
           std::abs(xyz[k + 2] - options.sensor_height_m) <= reach;
  };
  for (std::size_t k = 0; k < xyz.size(); k += 3)
    if (in_band(k))
      for (int a = 0; a < 2; ++a) lo[a] = std::min(lo[a], xyz[k + a]), hi[a] = std::max(hi[a], xyz[k + a]);
  if (!(lo[0] <= hi[0])) return {};
  const Vec2 origin(res * std::round(0.5 * (lo[0] + hi[0]) / res), res * std::round(0.5 * (lo[1] + hi[1]) / res));
  const double span = kKeyHalfRange * res;
  if (hi[0] - origin.x() >= span || origin.x() - lo[0] >= span || hi[1] - origin.y() >= span ||
      origin.y() - lo[1] >= span || std::abs(options.sensor_height_m) + reach >= span)
    throw InputError("point cloud", 0,
                     "the points within the height band span more than 65,534 voxels of " + std::to_string(res) +
                         " m (the OctoMap's key range): use a coarser resolution_m");
  octomap::OcTree tree(res);
  for (std::size_t k = 0; k < xyz.size(); k += 3)
    if (in_band(k))
      tree.updateNode(octomap::point3d(static_cast<float>(xyz[k] - origin.x()),
                                       static_cast<float>(xyz[k + 1] - origin.y()), static_cast<float>(xyz[k + 2])),
                      true, /*lazy_eval=*/true);
  tree.updateInnerOccupancy();
  std::vector<std::uint32_t> cells;
  io_detail::for_each_band_leaf(tree, options.sensor_height_m, options.band_m, [&](double x, double y, double h) {
    const long i0 = std::lround((x - h) / res), j0 = std::lround((y - h) / res), n = std::lround(2 * h / res);
    for (long i = i0; i < i0 + n; ++i)
      for (long j = j0; j < j0 + n; ++j) cells.push_back(cell_key(i, j));
  });
  std::sort(cells.begin(), cells.end());
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
  return footprint_boundary(cells, res, origin);
}

std::vector<std::array<Vec2, 2>> point_cloud_file_segments(const std::string& pcd_path,
                                                           const PointCloudOptions& options) {
  const PointCloud pc = read_point_cloud(pcd_path);
  try {
    return point_cloud_segments(pc.xyz, options);
  } catch (const InputError& e) {
    throw InputError(pcd_path, 0, std::string(e.what()).substr(std::string("point cloud: ").size()));
  }
}

PointCloud point_cloud_from_memory(const std::string& bytes, const std::string& name) {
  const PcdHeader h = parse_header(bytes, name);
  PointCloud pc;
  if (h.data == "binary") read_binary(bytes, h, name, pc);
  else read_ascii(bytes, h, name, pc);
  return pc;
}

PointCloud read_point_cloud(const std::string& pcd_path) {
  return point_cloud_from_memory(io_detail::read_bounded_file(pcd_path, kMaxPointCloudBytes, "point cloud"), pcd_path);
}

}  // namespace umbra
