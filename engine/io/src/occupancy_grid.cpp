// The ROS map_server format: a YAML file and its PGM image.
#include "umbra/occupancy_grid.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "read_bounded.hpp"
#include "umbra/error.hpp"
#include "umbra/occupancy_segments.hpp"
#include "umbra/outlines.hpp"

namespace umbra {
namespace {

// What the YAML says, before the image is read.
struct MapYaml {
  std::string image;
  int image_line = 0;
  double resolution_m = 0;
  Vec2 origin{0, 0};
  double yaw_rad = 0;
  double occupied_thresh = 0.65, free_thresh = 0.196;  // map_server's usual values
  bool negate = false;
  std::string mode = "trinary";
};

// The PGM's pixels, first row the image's top.
struct Pgm {
  int width = 0, height = 0, maxval = 0;
  std::vector<std::uint16_t> pixels;
};

int line_of(const YAML::Node& n) { return n.Mark().line + 1; }

template <class T>
T yaml_value(const YAML::Node& n, const std::string& file, const std::string& key) {
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    throw InputError(file, line_of(n), "bad value for '" + key + "'");
  }
}

double finite_value(const YAML::Node& n, const std::string& file, const std::string& key) {
  const double v = yaml_value<double>(n, file, key);
  if (!std::isfinite(v)) throw InputError(file, line_of(n), "'" + key + "' is not a finite number");
  return v;
}

double threshold(const YAML::Node& root, const std::string& file, const char* key, double fallback) {
  const YAML::Node n = root[key];
  if (!n) return fallback;
  const double v = finite_value(n, file, key);
  if (v < 0 || v > 1) throw InputError(file, line_of(n), std::string("'") + key + "' must lie in [0, 1]");
  return v;
}

void read_origin(const YAML::Node& root, const std::string& file, MapYaml& m) {
  const YAML::Node o = root["origin"];
  if (!o) throw InputError(file, line_of(root), "missing 'origin' ([x, y, yaw])");
  if (!o.IsSequence() || (o.size() != 2 && o.size() != 3))
    throw InputError(file, line_of(o), "'origin' must be a list [x, y, yaw]");
  m.origin = Vec2(finite_value(o[0], file, "origin"), finite_value(o[1], file, "origin"));
  if (o.size() == 3) m.yaw_rad = finite_value(o[2], file, "origin");
  if (std::abs(m.origin.x()) > kMaxLocalCoordinateM || std::abs(m.origin.y()) > kMaxLocalCoordinateM)
    throw InputError(file, line_of(o), "'origin' is more than 1e9 m away");
}

MapYaml parse_map_yaml(const std::string& text, const std::string& file) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(file, e.mark.line + 1, "malformed YAML: " + e.msg);
  }
  if (!root.IsMap()) throw InputError(file, line_of(root), "an occupancy grid YAML must be a mapping of key: value");
  MapYaml m;
  const YAML::Node image = root["image"], res = root["resolution"];
  if (!image) throw InputError(file, line_of(root), "missing 'image' (the PGM file)");
  m.image = yaml_value<std::string>(image, file, "image");
  m.image_line = line_of(image);
  if (m.image.empty()) throw InputError(file, line_of(image), "'image' is empty");
  if (!res) throw InputError(file, line_of(root), "missing 'resolution' (metres a cell)");
  m.resolution_m = finite_value(res, file, "resolution");
  if (!(m.resolution_m > 0)) throw InputError(file, line_of(res), "'resolution' must be positive");
  read_origin(root, file, m);
  m.occupied_thresh = threshold(root, file, "occupied_thresh", m.occupied_thresh);
  m.free_thresh = threshold(root, file, "free_thresh", m.free_thresh);
  if (const YAML::Node n = root["negate"]) {
    // map_server writes 0 or 1; true/false mean the same.
    const std::string v = yaml_value<std::string>(n, file, "negate");
    if (v == "1" || v == "true" || v == "True") m.negate = true;
    else if (v != "0" && v != "false" && v != "False") throw InputError(file, line_of(n), "'negate' must be 0 or 1");
  }
  if (const YAML::Node n = root["mode"]) {
    m.mode = yaml_value<std::string>(n, file, "mode");
    if (m.mode != "trinary" && m.mode != "scale" && m.mode != "raw")
      throw InputError(file, line_of(n), "'mode' must be trinary, scale or raw, not '" + m.mode + "'");
  }
  return m;
}

// A cursor over the PGM header: whitespace and '#' comments (to the end of
// the line) between tokens.
struct PgmCursor {
  std::string_view b;
  const std::string& file;
  std::size_t pos = 0;

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(file, 0, "byte " + std::to_string(pos) + ": " + what);
  }
  void skip_space() {
    while (pos < b.size()) {
      const char c = b[pos];
      if (c == '#') {
        while (pos < b.size() && b[pos] != '\n' && b[pos] != '\r') ++pos;
      } else if (c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f') {
        ++pos;
      } else {
        return;
      }
    }
  }
  // An unsigned decimal number of at most 9 digits.
  long number(const char* what) {
    skip_space();
    if (pos >= b.size()) fail(std::string("truncated: expected the ") + what);
    if (b[pos] < '0' || b[pos] > '9') fail(std::string("expected the ") + what + " as a decimal number");
    long v = 0;
    int digits = 0;
    while (pos < b.size() && b[pos] >= '0' && b[pos] <= '9') {
      if (++digits > 9) fail(std::string("the ") + what + " is too large");
      v = v * 10 + (b[pos++] - '0');
    }
    return v;
  }
};

void check_magic(std::string_view b, const std::string& file) {
  if (b.size() >= 4 && b.substr(0, 4) == "\x89PNG")
    throw InputError(file, 0,
                     "byte 0: a PNG image; only PGM (P5, P2) is read: convert it, e.g. `convert map.png map.pgm`");
  if (b.size() < 2 || b[0] != 'P') throw InputError(file, 0, "byte 0: not a PGM image (no P5 or P2 magic number)");
  if (b[1] == '1' || b[1] == '4') throw InputError(file, 0, "byte 0: a PBM (bitmap) image; only PGM (P5, P2) is read");
  if (b[1] == '3' || b[1] == '6') throw InputError(file, 0, "byte 0: a PPM (colour) image; only PGM (P5, P2) is read");
  if (b[1] != '5' && b[1] != '2') throw InputError(file, 0, "byte 0: not a PGM image (magic number P5 or P2 expected)");
}

void read_header(PgmCursor& cur, Pgm& img) {
  cur.pos = 2;
  const long w = cur.number("width"), h = cur.number("height");
  if (w <= 0 || h <= 0) cur.fail("width and height must be positive");
  if (w * h > kMaxOccupancyGridCells)
    cur.fail(std::to_string(w) + " x " + std::to_string(h) + " pixels, more than the limit " +
             std::to_string(kMaxOccupancyGridCells));
  const long maxval = cur.number("maxval");
  if (maxval < 1 || maxval > 65535) cur.fail("maxval must lie in 1..65535");
  img.width = static_cast<int>(w);
  img.height = static_cast<int>(h);
  img.maxval = static_cast<int>(maxval);
}

void read_binary_pixels(PgmCursor& cur, Pgm& img) {
  // Exactly one whitespace byte ends the header of a binary PGM.
  if (cur.pos >= cur.b.size()) cur.fail("truncated: no pixel data after the header");
  ++cur.pos;
  const std::size_t n = static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height);
  const std::size_t bpp = img.maxval > 255 ? 2 : 1;
  const std::size_t have = cur.b.size() - cur.pos;
  if (have < n * bpp) {
    const std::size_t row = have / (bpp * static_cast<std::size_t>(img.width));
    cur.fail("truncated pixel data: " + std::to_string(have) + " of " + std::to_string(n * bpp) + " bytes, row " +
             std::to_string(row) + " is incomplete");
  }
  img.pixels.resize(n);
  const auto* p = reinterpret_cast<const unsigned char*>(cur.b.data() + cur.pos);
  for (std::size_t k = 0; k < n; ++k) {
    const unsigned v = bpp == 2 ? (unsigned{p[2 * k]} << 8) | p[2 * k + 1] : p[k];
    if (v > static_cast<unsigned>(img.maxval)) {
      cur.pos += k * bpp;
      cur.fail("pixel value " + std::to_string(v) + " above maxval " + std::to_string(img.maxval) + " (row " +
               std::to_string(k / static_cast<std::size_t>(img.width)) + ")");
    }
    img.pixels[k] = static_cast<std::uint16_t>(v);
  }
}

void read_ascii_pixels(PgmCursor& cur, Pgm& img) {
  const std::size_t n = static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height);
  // Each value takes a digit and a separator: a header claiming more pixels
  // than the bytes can hold is truncated, found before allocating for it.
  if (cur.b.size() - cur.pos < 2 * n - 1)
    cur.fail("truncated pixel data: " + std::to_string(cur.b.size() - cur.pos) + " bytes cannot hold " +
             std::to_string(n) + " ASCII values");
  img.pixels.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::string row = "pixel of row " + std::to_string(k / static_cast<std::size_t>(img.width));
    const long v = cur.number(row.c_str());
    if (v > img.maxval) cur.fail("pixel value " + std::to_string(v) + " above maxval " + std::to_string(img.maxval));
    img.pixels[k] = static_cast<std::uint16_t>(v);
  }
}

Pgm parse_pgm(std::string_view bytes, const std::string& file) {
  check_magic(bytes, file);
  PgmCursor cur{bytes, file};
  Pgm img;
  read_header(cur, img);
  if (bytes[1] == '5') read_binary_pixels(cur, img);
  else read_ascii_pixels(cur, img);
  return img;
}

// One pixel as map_server makes it (see the header).
std::int8_t occupancy_of(unsigned v, int maxval, const MapYaml& m) {
  if (m.mode == "raw") return v <= 100 ? static_cast<std::int8_t>(v) : std::int8_t{-1};
  const double p = m.negate ? double(v) / maxval : double(maxval - static_cast<int>(v)) / maxval;
  if (p > m.occupied_thresh) return 100;
  if (p < m.free_thresh) return 0;
  if (m.mode == "trinary" || !(m.occupied_thresh > m.free_thresh)) return -1;
  return static_cast<std::int8_t>(std::lround(99.0 * (p - m.free_thresh) / (m.occupied_thresh - m.free_thresh)));
}

OccupancyGridMap to_map(const MapYaml& m, const Pgm& img, const std::string& image_name) {
  OccupancyGridMap g;
  g.width = img.width;
  g.height = img.height;
  g.resolution_m = m.resolution_m;
  g.origin = m.origin;
  g.yaw_rad = m.yaw_rad;
  g.image = image_name;
  // trinary and scale write 100 exactly for p > occupied_thresh; raw
  // values are the occupancy in percent.
  g.occupied_threshold =
      m.mode == "raw" ? std::min(100, static_cast<int>(std::floor(m.occupied_thresh * 100.0)) + 1) : 100;
  g.cells.resize(img.pixels.size());
  const auto w = static_cast<std::size_t>(img.width);
  for (std::size_t r = 0; r < static_cast<std::size_t>(img.height); ++r) {
    const std::size_t j = static_cast<std::size_t>(img.height) - 1 - r;  // the image's first row is the top
    for (std::size_t i = 0; i < w; ++i) g.cells[j * w + i] = occupancy_of(img.pixels[r * w + i], img.maxval, m);
  }
  return g;
}

}  // namespace

OccupancyGridMap occupancy_grid_from_memory(const std::string& yaml, const std::string& yaml_name,
                                            std::string_view image, const std::string& image_name) {
  const MapYaml m = parse_map_yaml(yaml, yaml_name);
  return to_map(m, parse_pgm(image, image_name), image_name);
}

OccupancyGridMap read_occupancy_grid(const std::string& yaml_path) {
  const std::string text = io_detail::read_bounded_file(yaml_path, kMaxOccupancyYamlBytes, "occupancy grid YAML");
  const MapYaml m = parse_map_yaml(text, yaml_path);
  std::filesystem::path img = m.image;
  if (img.is_relative()) img = std::filesystem::path(yaml_path).parent_path() / img;
  const std::string image_path = img.string();
  std::string bytes;
  try {
    bytes = io_detail::read_bounded_file(image_path, kMaxOccupancyImageBytes, "occupancy grid image");
  } catch (const InputError& e) {
    // Say which YAML named it: the image's path is often the surprise.
    throw InputError(image_path, 0,
                     std::string(e.what()).substr(image_path.size() + 2) + " (the image named at " + yaml_path + ":" +
                         std::to_string(m.image_line) + ")");
  }
  return to_map(m, parse_pgm(bytes, image_path), image_path);
}

std::vector<std::array<Vec2, 2>> occupancy_grid_file_segments(const std::string& yaml_path) {
  const OccupancyGridMap g = read_occupancy_grid(yaml_path);
  return occupancy_grid_segments(g.cells, g.width, g.height, g.resolution_m, g.origin, g.yaw_rad, g.occupied_threshold);
}

}  // namespace umbra
