// Static occluders from occupancy grids (umbra/occupancy_segments.hpp,
// umbra/occupancy_grid.hpp) and point clouds (umbra/point_cloud.hpp): the
// boundary extraction on hand-made grids, the map_server and PCD readers on
// files written here, bad files, and closed-form shadows through the Engine.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "umbra/engine.hpp"
#include "umbra/error.hpp"
#include "umbra/kernels/boundary.hpp"
#include "umbra/occupancy_grid.hpp"
#include "umbra/occupancy_segments.hpp"
#include "umbra/point_cloud.hpp"

namespace umbra {
namespace {

using Segments = std::vector<std::array<Vec2, 2>>;

// A segment as a canonical tuple (end points sorted, rounded to 1e-9 m), so
// sets of segments compare regardless of order and direction.
std::set<std::array<double, 4>> canon(const Segments& s) {
  std::set<std::array<double, 4>> out;
  auto r = [](double v) { return std::round(v * 1e9) / 1e9 + 0.0; };
  for (const auto& g : s) {
    std::array<double, 4> a{r(g[0].x()), r(g[0].y()), r(g[1].x()), r(g[1].y())};
    if (std::make_pair(a[2], a[3]) < std::make_pair(a[0], a[1])) a = {a[2], a[3], a[0], a[1]};
    out.insert(a);
  }
  return out;
}

// A grid from rows written top row first (as one reads them), '#' occupied,
// '?' unknown, anything else free; returned in OccupancyGrid order (row 0
// the bottom).
std::vector<std::int8_t> grid(const std::vector<std::string>& rows_top_first) {
  const std::size_t h = rows_top_first.size(), w = rows_top_first[0].size();
  std::vector<std::int8_t> g(w * h);
  for (std::size_t r = 0; r < h; ++r)
    for (std::size_t i = 0; i < w; ++i) {
      const char c = rows_top_first[r][i];
      g[(h - 1 - r) * w + i] = c == '#' ? 100 : c == '?' ? -1 : 0;
    }
  return g;
}

Segments segs(const std::vector<std::string>& rows, double res = 1, Vec2 origin = {0, 0}, double yaw = 0) {
  const auto g = grid(rows);
  return occupancy_grid_segments(g, static_cast<int>(rows[0].size()), static_cast<int>(rows.size()), res, origin, yaw,
                                 65);
}

TEST(OccupancySegments, ASingleCellIsItsSquare) {
  const Segments s = segs({"...", ".#.", "..."}, 0.5, {10, 20});
  // Cell (1, 1): [10.5, 11] x [20.5, 21].
  EXPECT_EQ(canon(s), (std::set<std::array<double, 4>>{
                          {10.5, 20.5, 11, 20.5}, {10.5, 21, 11, 21}, {10.5, 20.5, 10.5, 21}, {11, 20.5, 11, 21}}));
}

TEST(OccupancySegments, AnLShapeHasSixSidesAndUnknownIsFree) {
  // Cells (0,0), (1,0), (0,1) (row 0 the bottom), the unknown cell free.
  const Segments s = segs({"#?", "##"});
  EXPECT_EQ(canon(s), (std::set<std::array<double, 4>>{
                          {0, 0, 2, 0}, {1, 1, 2, 1}, {0, 2, 1, 2}, {0, 0, 0, 2}, {1, 1, 1, 2}, {2, 0, 2, 1}}));
}

TEST(OccupancySegments, AWallOfAHundredCellsIsFourSegments) {
  std::vector<std::int8_t> g(102 * 3, 0);
  for (int i = 1; i <= 100; ++i) g[1 * 102 + i] = 90;
  const Segments s = occupancy_grid_segments(g, 102, 3, 0.1, {0, 0}, 0, 65);
  EXPECT_EQ(canon(s), (std::set<std::array<double, 4>>{
                          {0.1, 0.1, 10.1, 0.1}, {0.1, 0.2, 10.1, 0.2}, {0.1, 0.1, 0.1, 0.2}, {10.1, 0.1, 10.1, 0.2}}));
  // Below the threshold nothing occupies; at it, everything.
  EXPECT_TRUE(occupancy_grid_segments(g, 102, 3, 0.1, {0, 0}, 0, 91).empty());
  EXPECT_EQ(occupancy_grid_segments(g, 102, 3, 0.1, {0, 0}, 0, 90).size(), 4u);
}

TEST(OccupancySegments, YawRotatesAboutTheOrigin) {
  // One cell at (2, 0) of a 3 x 1 grid, yaw 90 degrees about (5, 5): the
  // grid's x axis points along world +y.
  const Segments s = segs({"..#"}, 1, {5, 5}, M_PI / 2);
  EXPECT_EQ(canon(s), (std::set<std::array<double, 4>>{{4, 7, 5, 7}, {4, 8, 5, 8}, {4, 7, 4, 8}, {5, 7, 5, 8}}));
}

TEST(OccupancySegments, CheckerboardAndBorderCells) {
  // Runs continue where the occupied side switches: a 2 x 2 checkerboard has
  // one run across the middle each way and one border piece per occupied
  // cell and side: 6.
  const Segments s = segs({"#.", ".#"});
  EXPECT_EQ(canon(s), (std::set<std::array<double, 4>>{
                          {0, 1, 2, 1}, {1, 0, 1, 2}, {0, 2, 1, 2}, {0, 1, 0, 2}, {1, 0, 2, 0}, {2, 0, 2, 1}}));
  std::vector<std::uint8_t> occ = {1, 0, 0, 1};
  EXPECT_EQ(kernels::boundary_runs(occ, 2, 2, {}), 6u);
  // A span shorter than the count gets the first runs only.
  std::vector<kernels::EdgeRun> two(2);
  EXPECT_EQ(kernels::boundary_runs(occ, 2, 2, two), 6u);
  EXPECT_EQ(two[0].y0, 0);
  // A full grid's boundary is its border.
  EXPECT_EQ(canon(segs({"##", "##"})),
            (std::set<std::array<double, 4>>{{0, 0, 2, 0}, {0, 2, 2, 2}, {0, 0, 0, 2}, {2, 0, 2, 2}}));
  EXPECT_TRUE(segs({"..", "?."}).empty());
}

TEST(OccupancySegments, RejectsMisuse) {
  std::vector<std::int8_t> g(6, 0);
  EXPECT_THROW(occupancy_grid_segments(g, 2, 2, 1, {0, 0}, 0, 65), std::invalid_argument);  // 6 != 4
  EXPECT_THROW(occupancy_grid_segments(g, 3, 2, 0, {0, 0}, 0, 65), std::invalid_argument);  // resolution
  EXPECT_THROW(occupancy_grid_segments(g, 3, 2, -1, {0, 0}, 0, 65), std::invalid_argument);
  EXPECT_THROW(occupancy_grid_segments(g, 3, 2, 1, {NAN, 0}, 0, 65), std::invalid_argument);
  EXPECT_THROW(occupancy_grid_segments(g, 3, 2, 1, {0, 0}, 0, 0), std::invalid_argument);  // threshold
  EXPECT_THROW(occupancy_grid_segments(g, -3, -2, 1, {0, 0}, 0, 65), std::invalid_argument);
  EXPECT_THROW(occupancy_grid_segments(g, 1 << 20, 1 << 20, 1, {0, 0}, 0, 65), std::invalid_argument);
}

// Files of a test in their own temporary folder.
struct TempDir {
  std::filesystem::path dir;
  explicit TempDir(const std::string& name) : dir(std::filesystem::temp_directory_path() / ("umbra_" + name)) {
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
  }
  ~TempDir() { std::filesystem::remove_all(dir); }
  std::string write(const std::string& name, const std::string& bytes) const {
    const std::string p = (dir / name).string();
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  }
};

// A P5 image of rows (top first): '#' -> `dark`, '?' -> 205 (map_server's
// unknown grey), else `light`.
std::string pgm_p5(const std::vector<std::string>& rows, unsigned char dark = 0, unsigned char light = 254) {
  std::string s =
      "P5\n# written by the test\n" + std::to_string(rows[0].size()) + " " + std::to_string(rows.size()) + "\n255\n";
  for (const std::string& r : rows)
    for (char c : r) s += static_cast<char>(c == '#' ? dark : c == '?' ? 205 : light);
  return s;
}

std::string map_yaml(const std::string& image, const std::string& extra = "") {
  return "image: " + image +
         "\nresolution: 0.5\norigin: [-1.0, 2.0, 0.0]\noccupied_thresh: 0.65\nfree_thresh: 0.196\n" + "negate: 0\n" +
         extra;
}

TEST(OccupancyGridFile, P5AndP2ReadTheSameCellsTopRowFirst) {
  TempDir t("grid_p5_p2");
  const std::vector<std::string> rows = {"#..", "...", "?.#"};
  t.write("a.pgm", pgm_p5(rows));
  t.write("b.pgm", "P2 # comment after the magic\n3 # width\n3\n255\n0 254 254\n254 254 254\n205 254 0\n");
  const std::string ya = t.write("a.yaml", map_yaml("a.pgm")), yb = t.write("b.yaml", map_yaml("b.pgm"));
  const OccupancyGridMap a = read_occupancy_grid(ya), b = read_occupancy_grid(yb);
  EXPECT_EQ(a.cells, b.cells);
  ASSERT_EQ(a.width, 3);
  ASSERT_EQ(a.height, 3);
  EXPECT_EQ(a.cells, grid(rows));  // the image's top row is the grid's last
  EXPECT_EQ(a.cells[0], -1);       // 205: p = 0.196..., between the thresholds
  EXPECT_DOUBLE_EQ(a.resolution_m, 0.5);
  EXPECT_EQ(a.origin, Vec2(-1, 2));
  EXPECT_EQ(a.image, (t.dir / "a.pgm").string());
  // The top-left pixel is cell (0, 2): [-1, -0.5] x [3, 3.5].
  const auto s = canon(occupancy_grid_file_segments(ya));
  EXPECT_TRUE(s.count({-1, 3, -0.5, 3}));
  EXPECT_TRUE(s.count({-1, 3.5, -0.5, 3.5}));
  EXPECT_EQ(s.size(), 8u);
}

TEST(OccupancyGridFile, NegateThresholdsAndSixteenBits) {
  TempDir t("grid_negate");
  // Negated: bright is occupied. 200/255 = 0.78 > 0.65 occupied; 150/255 =
  // 0.59 not, unless occupied_thresh is lowered to 0.5.
  t.write("n.pgm", pgm_p5({"#", "."}, 150, 200));  // '#' -> 150 (the top row), '.' -> 200
  const std::string clean = "image: n.pgm\nresolution: 1\norigin: [0, 0, 0]\nnegate: 1\n";
  const std::string y2 = t.write("n2.yaml", clean), y3 = t.write("n3.yaml", clean + "occupied_thresh: 0.5\n");
  EXPECT_EQ(read_occupancy_grid(y2).cells, (std::vector<std::int8_t>{100, -1}));
  EXPECT_EQ(read_occupancy_grid(y3).cells, (std::vector<std::int8_t>{100, 100}));
  // 16-bit P5, most significant byte first: 0 (occupied) and 65535 (free).
  std::string p16 = "P5 2 1 65535\n";
  p16 += std::string("\x00\x00\xff\xff", 4);
  t.write("w.pgm", p16);
  const std::string y4 = t.write("w.yaml", "image: w.pgm\nresolution: 1\norigin: [0, 0]\n");
  EXPECT_EQ(read_occupancy_grid(y4).cells, (std::vector<std::int8_t>{100, 0}));
  // scale: between the thresholds, 99 (p - free) / (occ - free).
  t.write("s.pgm", "P2 1 1 100 50\n");  // p = 0.5
  const std::string y5 = t.write("s.yaml", "image: s.pgm\nresolution: 1\norigin: [0,0,0]\nmode: scale\n");
  EXPECT_EQ(read_occupancy_grid(y5).cells[0], std::lround(99 * (0.5 - 0.196) / (0.65 - 0.196)));
  // raw: the pixel is the occupancy in percent (above 100: unknown), never
  // negated; occupied above occupied_thresh * 100. An absolute image path.
  const std::string raw = t.write("r.pgm", "P2 3 1 255 64 66 200\n");
  const std::string y6 =
      t.write("r.yaml", "image: " + raw + "\nresolution: 1\norigin: [0,0,0]\nmode: raw\nnegate: 1\n");
  const OccupancyGridMap r = read_occupancy_grid(y6);
  EXPECT_EQ(r.cells, (std::vector<std::int8_t>{64, 66, -1}));
  EXPECT_EQ(r.occupied_threshold, 66);
  EXPECT_EQ(occupancy_grid_file_segments(y6).size(), 4u);  // the middle cell only
}

// What the reader rejects, each with the file named in the message.
void expect_input_error(const std::string& yaml_path, const std::string& named, const std::string& what) {
  try {
    read_occupancy_grid(yaml_path);
    ADD_FAILURE() << yaml_path << ": no error, expected " << what;
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(named), std::string::npos) << m;
    EXPECT_NE(m.find(what), std::string::npos) << m;
  }
}

TEST(OccupancyGridFile, BadFilesThrowInputErrorNamingTheFileAndPlace) {
  TempDir t("grid_bad");
  const std::string good = pgm_p5({"#."});
  struct Case {
    std::string yaml, image, named, what;
  };
  const std::vector<Case> cases = {
      {"image: i.pgm\nresolution: -0.5\norigin: [0, 0, 0]\n", good, "y.yaml:2", "'resolution' must be positive"},
      {"image: i.pgm\nresolution: 0\norigin: [0, 0, 0]\n", good, "y.yaml:2", "positive"},
      {"image: i.pgm\norigin: [0, 0, 0]\n", good, "y.yaml", "missing 'resolution'"},
      {"resolution: 1\norigin: [0, 0, 0]\n", good, "y.yaml", "missing 'image'"},
      {"image: i.pgm\nresolution: 1\norigin: 3\n", good, "y.yaml:3", "'origin' must be a list"},
      {"image: i.pgm\nresolution: [1\norigin: [0, 0, 0]\n", good, "y.yaml", "malformed YAML"},
      {"image: i.pgm\nresolution: 1\norigin: [0, 0, 0]\noccupied_thresh: 1.5\n", good, "y.yaml:4", "[0, 1]"},
      {"image: i.pgm\nresolution: 1\norigin: [0, 0, 0]\nmode: fancy\n", good, "y.yaml:4", "'mode'"},
      {"image: i.pgm\nresolution: 1\norigin: [0, 0, 0]\nnegate: maybe\n", good, "y.yaml:4", "'negate'"},
      {"image: missing.pgm\nresolution: 1\norigin: [0, 0, 0]\n", good,
       "missing.pgm: cannot open occupancy grid image: no such file (the image named at ", "y.yaml:1)"},
      {"image: i.pgm\nresolution: 1\norigin: [0, 0, 0]\n", "P6\n2 1\n255\nxxxxxx", "i.pgm", "PPM"},
      {"image: i.pgm\nresolution: 1\norigin: [0, 0, 0]\n", "\x89PNG\r\n", "i.pgm", "PNG"},
      {"image: i.pgm\nresolution: 1\norigin: [0, 0, 0]\n", "GIF89a", "i.pgm", "byte 0: not a PGM"},
      {"image: i.pgm\nresolution: 1\norigin: [0, 0, 0]\n", "P5\n2 1\n255\n\x01", "i.pgm", "truncated pixel data"},
      {"image: i.pgm\nresolution: 1\norigin: [0, 0, 0]\n", "P5\n2 x\n255\n\x01\x01", "i.pgm:", "byte 5"},
      {"image: i.pgm\nresolution: 1\norigin: [0, 0, 0]\n", "P5\n0 1\n255\n", "i.pgm", "positive"},
      {"image: i.pgm\nresolution: 1\norigin: [0, 0, 0]\n", "P5\n100000 100000\n255\n", "i.pgm", "more than the limit"},
      {"image: i.pgm\nresolution: 1\norigin: [0, 0, 0]\n", "P5\n2 1\n0\n\x00\x00", "i.pgm", "maxval"},
      {"image: i.pgm\nresolution: 1\norigin: [0, 0, 0]\n", "P5\n2 1\n100\n\x01\xc8", "i.pgm", "above maxval"},
      {"image: i.pgm\nresolution: 1\norigin: [0, 0, 0]\n", "P2\n2 2\n255\n0 0\n0    \n", "i.pgm", "row 1"},
      {"image: i.pgm\nresolution: 1\norigin: [0, 0, 0]\n", "P2\n2 1\n255\n0 -1", "i.pgm", "decimal number"},
  };
  for (const Case& c : cases) {
    t.write("i.pgm", c.image);
    expect_input_error(t.write("y.yaml", c.yaml), c.named, c.what);
  }
  expect_input_error((t.dir / "nope.yaml").string(), "nope.yaml", "no such file");
}

// Lane 100 m x 8 m along x (|y| <= 4), the ego at the origin.
RoadNetwork straight_road() {
  Lanelet l;
  l.id = 1;
  l.left_bound = {Vec2(-10, 4), Vec2(90, 4)};
  l.right_bound = {Vec2(-10, -4), Vec2(90, -4)};
  l.types = {LaneletType::Urban};
  return road_network_from_lanelets({l});
}

// Whether the lane cell nearest to world point p was seen in the last step.
bool visible_at(const Engine& eng, Vec2 p) {
  const GridOcclusion& g = eng.grid();
  const Vec2 q = p - g.origin();
  std::size_t best = 0;
  double d = INFINITY;
  for (std::size_t k = 0; k < g.cell_count(); ++k) {
    const double e = std::hypot(g.cell_x()[k] - q.x(), g.cell_y()[k] - q.y());
    if (e < d) d = e, best = k;
  }
  EXPECT_LT(d, 0.25) << "no cell at " << p.x() << ", " << p.y();
  std::vector<std::uint32_t> cells;
  eng.cells(Engine::Cells::Visible, cells);
  return std::find(cells.begin(), cells.end(), best) != cells.end();
}

// A wall across x in [20, 21], y in [-1, 1], seen from (0, 0): its shadow is
// the cone |y| <= x / 20 behind it (the near corners (20, +-1) bound it).
void expect_wall_shadow(const Engine& eng) {
  EXPECT_TRUE(visible_at(eng, {10, 0}));       // in front of the wall
  EXPECT_TRUE(visible_at(eng, {19.6, 0.1}));   // just in front
  EXPECT_FALSE(visible_at(eng, {21.6, 0.1}));  // just behind
  EXPECT_FALSE(visible_at(eng, {40, 0}));
  EXPECT_FALSE(visible_at(eng, {40, 1.6}));   // slope 0.04 < 0.05: inside the cone
  EXPECT_TRUE(visible_at(eng, {40, 2.6}));    // slope 0.065: outside
  EXPECT_FALSE(visible_at(eng, {55, -2.5}));  // slope 0.045
  EXPECT_TRUE(visible_at(eng, {55, -3.4}));   // slope 0.062
  EXPECT_TRUE(visible_at(eng, {21.6, 1.6}));  // beside the wall's shadow
}

TEST(OccupancyGridFile, APgmWallHidesExactlyTheRoadInItsShadow) {
  TempDir t("grid_wall");
  // 0.5 m cells, origin (15, -5): 20 x 20 pixels cover [15, 25] x [-5, 5];
  // the wall is columns 10, 11 and (from the top) rows 8..11.
  std::vector<std::string> rows(20, std::string(20, '.'));
  for (int r = 8; r <= 11; ++r) rows[static_cast<std::size_t>(r)][10] = rows[static_cast<std::size_t>(r)][11] = '#';
  t.write("wall.pgm", pgm_p5(rows));
  const std::string y = t.write("wall.yaml", "image: wall.pgm\nresolution: 0.5\norigin: [15, -5, 0]\n");
  const Segments segs = occupancy_grid_file_segments(y);
  EXPECT_EQ(canon(segs),
            (std::set<std::array<double, 4>>{{20, -1, 21, -1}, {20, 1, 21, 1}, {20, -1, 20, 1}, {21, -1, 21, 1}}));
  const RoadNetwork net = straight_road();
  Engine eng(net, EngineConfig{}, 0.1, 4);
  eng.set_static_segments(segs);
  eng.step(0, EgoState{}, {});
  expect_wall_shadow(eng);
  // The same wall as a live grid through the engine, replacing nothing else.
  const OccupancyGridMap g = read_occupancy_grid(y);
  Engine live(net, EngineConfig{}, 0.1, 4);
  live.set_occupancy_grid(g.cells, g.width, g.height, g.resolution_m, g.origin, g.yaw_rad, 65);
  EXPECT_EQ(live.static_segment_count(), 4u);
  live.step(0, EgoState{}, {});
  expect_wall_shadow(live);
  // An empty grid replaces it: everything in range is seen.
  const std::vector<std::int8_t> empty(g.cells.size(), 0);
  live.set_occupancy_grid(empty, g.width, g.height, g.resolution_m, g.origin, g.yaw_rad, 65);
  EXPECT_EQ(live.static_segment_count(), 0u);
  live.step(1, EgoState{}, {});
  EXPECT_TRUE(visible_at(live, {40, 0}));
  EXPECT_THROW(live.set_occupancy_grid(empty, 3, 3, 0.5, {0, 0}, 0, 65), std::invalid_argument);
}

// A wall of points: the plane x = 20.05, y in (-1, 1), z from z0 to z1.
std::vector<double> wall_points(double z0, double z1) {
  std::vector<double> xyz;
  for (double y = -0.975; y < 1.0; y += 0.05)
    for (double z = z0; z <= z1 + 1e-9; z += 0.1) xyz.insert(xyz.end(), {20.05, y, z});
  return xyz;
}

TEST(PointCloud, AWallOfPointsInTheBandOccludesItsShadow) {
  PointCloudOptions o;  // 0.1 m voxels, 1.5 m +- 1 m
  const Segments segs = point_cloud_segments(wall_points(0.05, 3.05), o);
  // Voxels x in [20, 20.1], y in [-1, 1]: one rectangle.
  EXPECT_EQ(canon(segs), (std::set<std::array<double, 4>>{
                             {20, -1, 20.1, -1}, {20, 1, 20.1, 1}, {20, -1, 20, 1}, {20.1, -1, 20.1, 1}}));
  // Widen it to the wall of the grid test: x in [20, 21].
  std::vector<double> thick;
  const std::vector<double> w = wall_points(1, 2);
  for (double x = 20.05; x < 21; x += 0.1)
    for (std::size_t k = 0; k < w.size(); k += 3) thick.insert(thick.end(), {x, w[k + 1], w[k + 2]});
  const Segments t = point_cloud_segments(thick, o);
  EXPECT_EQ(t.size(), 4u);
  const RoadNetwork net = straight_road();
  Engine eng(net, EngineConfig{}, 0.1, 4);
  eng.set_static_segments(t);
  eng.step(0, EgoState{}, {});
  expect_wall_shadow(eng);
}

TEST(PointCloud, AWallOutsideTheHeightBandOccludesNothing) {
  PointCloudOptions o;
  EXPECT_TRUE(point_cloud_segments(wall_points(3.7, 5), o).empty());    // above 2.5 m + 0.1 m voxels
  EXPECT_TRUE(point_cloud_segments(wall_points(-2, -0.7), o).empty());  // below 0.5 m
  const RoadNetwork net = straight_road();
  Engine eng(net, EngineConfig{}, 0.1, 4);
  eng.set_static_segments(point_cloud_segments(wall_points(3.7, 5), o));
  eng.step(0, EgoState{}, {});
  EXPECT_TRUE(visible_at(eng, {40, 0}));
  // Far from 0 (UTM-like coordinates) the wall keeps its place.
  std::vector<double> far = wall_points(1, 2);
  for (std::size_t k = 0; k < far.size(); k += 3) far[k] += 500000, far[k + 1] += 5400000;
  const auto f = canon(point_cloud_segments(far, o));
  EXPECT_TRUE(f.count({500020, 5399999, 500020.1, 5399999}));
  // Too wide for the key range at 0.1 m, fine at 1 m.
  const std::vector<double> wide = {0, 0, 1.5, 10000, 0, 1.5};
  EXPECT_THROW(point_cloud_segments(wide, o), InputError);
  o.resolution_m = 1;
  EXPECT_EQ(point_cloud_segments(wide, o).size(), 8u);
  EXPECT_THROW(point_cloud_segments(std::vector<double>{1, 2}, o), InputError);
  o.resolution_m = 0;
  EXPECT_THROW(point_cloud_segments(wide, o), std::invalid_argument);
}

std::string pcd_header(const std::string& fields, const std::string& size, const std::string& type, std::size_t n,
                       const std::string& data) {
  return "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS " + fields + "\nSIZE " + size + "\nTYPE " +
         type + "\nCOUNT 1 1 1 1\nWIDTH " + std::to_string(n) + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " +
         std::to_string(n) + "\nDATA " + data + "\n";
}

TEST(PointCloud, AsciiAndBinaryPcdReadTheSamePoints) {
  TempDir t("pcd");
  const std::vector<std::array<float, 4>> pts = {{1.5f, -2.25f, 0.5f, 7}, {20.05f, 0.125f, 1.5f, 9}, {-3, 4, 2, 1}};
  std::string ascii = pcd_header("x y z intensity", "4 4 4 4", "F F F F", 3, "ascii");
  std::string binary = pcd_header("intensity x y z", "4 4 4 8", "F F F F", 3, "binary");
  for (const auto& p : pts) {
    char line[128];
    std::snprintf(line, sizeof line, "%.9g %.9g %.9g %.9g\n", p[0], p[1], p[2], p[3]);  // float round trip
    ascii += line;
    const double z = p[2];
    binary.append(reinterpret_cast<const char*>(&p[3]), 4);
    binary.append(reinterpret_cast<const char*>(&p[0]), 8);  // x, y as float
    binary.append(reinterpret_cast<const char*>(&z), 8);     // z as double
  }
  const PointCloud a = read_point_cloud(t.write("a.pcd", ascii)), b = read_point_cloud(t.write("b.pcd", binary));
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(a.xyz, b.xyz);
  EXPECT_EQ(a.xyz[3], static_cast<double>(20.05f));
  EXPECT_DOUBLE_EQ(a.xyz[5], 1.5);
  // NaN points (no return) are dropped.
  const PointCloud c = read_point_cloud(
      t.write("c.pcd", pcd_header("x y z i", "4 4 4 4", "F F F F", 2, "ascii") + "nan nan nan 0\n1 2 3 4\n"));
  EXPECT_EQ(c.xyz, (std::vector<double>{1, 2, 3}));
  // The file reader and the segments agree with the in-memory path.
  std::string wall = pcd_header("x y z i", "4 4 4 4", "F F F F", wall_points(1, 2).size() / 3, "ascii");
  const auto w = wall_points(1, 2);
  for (std::size_t k = 0; k < w.size(); k += 3)
    wall += std::to_string(w[k]) + " " + std::to_string(w[k + 1]) + " " + std::to_string(w[k + 2]) + " 0\n";
  EXPECT_EQ(point_cloud_file_segments(t.write("w.pcd", wall)).size(), 4u);
}

TEST(PointCloud, BadPcdFilesThrowInputErrorNamingTheFile) {
  TempDir t("pcd_bad");
  const std::string h3 = pcd_header("x y z i", "4 4 4 4", "F F F F", 2, "ascii");
  struct Case {
    std::string bytes, what;
  };
  const std::vector<Case> cases = {
      {h3 + "1 2 3 4\n", "truncated: 1 of 2 points"},
      {h3 + "1 2 3 4\n1 2 3\n", "3 values"},
      {h3 + "1 2 3 4\n1 2 x 4\n", "'x' is not a number"},
      {h3 + "1 2 3 4\n1 2 3 4\n5 6 7 8\n", "more data lines"},
      {pcd_header("x y i j", "4 4 4 4", "F F F F", 1, "ascii") + "1 2 3 4\n", "no field 'z'"},
      {pcd_header("x y z i", "4 4 4 4", "F F U F", 1, "ascii") + "1 2 3 4\n", "field 'z' must be"},
      {pcd_header("x y z i", "4 4 4", "F F F F", 1, "ascii"), "SIZE has 3 values"},
      {pcd_header("x y z i", "4 4 4 4", "F F F F", 2, "binary") + std::string(20, '\0'), "truncated binary data"},
      {pcd_header("x y z i", "4 4 4 4", "F F F F", 2, "binary_compressed"), "binary_compressed"},
      {pcd_header("x y z i", "4 4 4 4", "F F F F", 2, "xml"), "DATA must be"},
      {"VERSION 0.7\nFIELDS x y z\nWIDTH 2\nPOINTS 3\nDATA ascii\n", "POINTS = 3"},
      {"VERSION 0.7\nFIELDS x y z\nWIDTH 99999999999\nDATA ascii\n", "more than the limit"},
      {"VERSION 0.7\nFIELDS x y z\nCOLOR red\nDATA ascii\n", "unknown PCD header key"},
      {"ply\nformat ascii 1.0\n", "unknown PCD header key"},
      {"VERSION 0.7\nFIELDS x y z\nWIDTH 1\n", "no DATA line"},
      {"VERSION 0.7\nFIELDS x y z\nWIDTH -4\nDATA ascii\n", "non-negative integer"},
  };
  for (const Case& c : cases) {
    const std::string p = t.write("bad.pcd", c.bytes);
    try {
      read_point_cloud(p);
      ADD_FAILURE() << "no error for: " << c.what;
    } catch (const InputError& e) {
      const std::string m = e.what();
      EXPECT_EQ(m.rfind(p, 0), 0u) << m;
      EXPECT_NE(m.find(c.what), std::string::npos) << m;
    }
  }
  EXPECT_THROW(read_point_cloud((t.dir / "none.pcd").string()), InputError);
}

}  // namespace
}  // namespace umbra
