// The PNG renderer behind `umbra run`: sizes, colours where things are drawn,
// the view helper, and graceful handling of empty or degenerate input.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <cairo.h>
#include <gtest/gtest.h>

#include "render.hpp"

namespace umbra::render {
namespace {

namespace fs = std::filesystem;

struct Rgb {
  int r, g, b;
};

// A PNG read back with Cairo.
class Png {
 public:
  explicit Png(const std::string& path) : surface_(cairo_image_surface_create_from_png(path.c_str())) {}
  ~Png() { cairo_surface_destroy(surface_); }
  Png(const Png&) = delete;
  Png& operator=(const Png&) = delete;

  bool ok() const { return cairo_surface_status(surface_) == CAIRO_STATUS_SUCCESS; }
  int width() const { return cairo_image_surface_get_width(surface_); }
  int height() const { return cairo_image_surface_get_height(surface_); }

  // RGB24 and ARGB32 both store one native-endian 0xAARRGGBB word per pixel;
  // the renderer's images are opaque, so premultiplication does not matter.
  Rgb at(int x, int y) const {
    const unsigned char* row = cairo_image_surface_get_data(surface_) + y * cairo_image_surface_get_stride(surface_);
    const std::uint32_t p = reinterpret_cast<const std::uint32_t*>(row)[x];
    return {static_cast<int>((p >> 16) & 0xff), static_cast<int>((p >> 8) & 0xff), static_cast<int>(p & 0xff)};
  }

 private:
  cairo_surface_t* surface_;
};

// Translucent red over white: clearly more red than anything else.
bool is_occluded_red(const Rgb& c) {
  constexpr int kMinRed = 200;
  constexpr int kMinLead = 60;
  return c.r >= kMinRed && c.r - c.g >= kMinLead && c.r - c.b >= kMinLead;
}
bool is_white(const Rgb& c) { return c.r == 255 && c.g == 255 && c.b == 255; }

// An axis-aligned world square as a quad.
Quad square(double x, double y, double side) {
  return Quad{{Vec2(x, y), Vec2(x + side, y), Vec2(x + side, y + side), Vec2(x, y + side)}};
}

std::vector<Vec2> box(double x0, double y0, double x1, double y1) { return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}; }

class Render : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device rd;
    dir_ = fs::temp_directory_path() /
           ("umbra_render_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(rd()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }

  fs::path dir_;
};

// A 100 m x 50 m world: a road strip along the bottom with a sidewalk, the ego on
// it, and a 16 m block of occluded 1 m cells centred on (50, 25), well clear of
// the sensor circle, the title, the legend and the scale bar.
FrameScene synthetic_scene() {
  FrameScene s;
  s.road_polygons = {box(0, 0, 100, 8), box(0, 8, 100, 10)};
  s.road_walkable = {false, true};
  for (int i = 0; i < 30; ++i)
    for (int j = 0; j < 8; ++j) s.visible_cells.push_back(square(i, j, 1));
  for (int i = 0; i < 16; ++i)
    for (int j = 0; j < 16; ++j) s.occluded_cells.push_back(square(42 + i, 17 + j, 1));
  s.obstacles = {box(18, 2, 22.5, 4), box(70, 4.5, 74.5, 6.3)};
  s.obstacle_visible = {true, false};
  s.route = {{0, 4}, {50, 4}, {100, 4}};
  s.ego_position = {10, 4};
  s.ego_heading_rad = 0.3;
  s.sensor_range_m = 25;
  s.title = "step 12  t=1.2 s  occluded 256 m2";
  return s;
}

const View kSyntheticView{{0, 0}, {100, 50}};

// Whether some pixel within `radius` px of (x, y) is not white.
bool drawn_near(const Png& png, double x, double y, int radius) {
  for (int dy = -radius; dy <= radius; ++dy)
    for (int dx = -radius; dx <= radius; ++dx) {
      const int px = static_cast<int>(std::lround(x)) + dx, py = static_cast<int>(std::lround(y)) + dy;
      if (px >= 0 && py >= 0 && px < png.width() && py < png.height() && !is_white(png.at(px, py))) return true;
    }
  return false;
}

// Two sensor fields on an empty scene: a full circle and a 90 deg wedge
// looking along +x; each with its mount dot. Points on the wedge's arc and
// sides are drawn, the rest of its circle is not.
TEST_F(Render, SensorFieldsDrawCirclesWedgesAndMounts) {
  FrameScene s;
  s.ego_position = {50, 25};
  s.ego_length_m = s.ego_width_m = 0;  // no ego box in the way
  s.sensor_range_m = 0;                // the view reaches as far as the fields
  s.sensors = {{{40, 25}, 0.0, 8, 360}, {{60, 25}, 0.0, 8, 90}};
  const std::string path = file("sensors.png");
  write_frame_png(path, s, kSyntheticView, 1000);
  const Png png(path);
  ASSERT_TRUE(png.ok());
  const double cx = png.width() / 2.0, cy = png.height() / 2.0, k = png.width() / 100.0;
  auto img = [&](double wx, double wy) { return std::pair<double, double>{cx + (wx - 50) * k, cy - (wy - 25) * k}; };
  // The margins make the scale slightly below k (about 2.5%): 18 m from the
  // centre that is under 5 px, and every point tested as not drawn is
  // metres (tens of px) from anything drawn.
  constexpr int kNear = 6;
  auto drawn = [&](double wx, double wy) {
    const auto [x, y] = img(wx, wy);
    return drawn_near(png, x, y, kNear);
  };
  EXPECT_TRUE(drawn(40, 33));  // the circle, top
  EXPECT_TRUE(drawn(32, 25));  // the circle, left
  EXPECT_TRUE(drawn(40, 25));  // its mount
  EXPECT_TRUE(drawn(68, 25));  // the wedge's arc, on its heading
  EXPECT_TRUE(drawn(60, 25));  // its mount
  const double d = 4 / std::sqrt(2.0);
  EXPECT_TRUE(drawn(60 + d, 25 + d));  // its left side, half way out
  EXPECT_TRUE(drawn(60 + d, 25 - d));  // its right side
  EXPECT_FALSE(drawn(60, 33));         // 90 deg off its heading: outside the wedge
  EXPECT_FALSE(drawn(52, 25));         // behind it
  EXPECT_FALSE(drawn(36, 21));         // inside the circle: only the outline is drawn
  // The view reaches around every field.
  const View v = view_around(s, 0);
  EXPECT_LE(v.lo.x(), 32);
  EXPECT_GE(v.hi.x(), 68);
}

TEST_F(Render, FrameHasTheSizeAndTheColours) {
  constexpr int kWidth = 1000;
  const std::string path = file("frame.png");
  write_frame_png(path, synthetic_scene(), kSyntheticView, kWidth);
  ASSERT_TRUE(fs::exists(path));

  const Png png(path);
  ASSERT_TRUE(png.ok());
  EXPECT_EQ(png.width(), kWidth);
  // The height follows the view's 2:1 aspect, give or take the renderer's margin.
  EXPECT_NEAR(png.height(), kWidth / 2, kWidth / 2 * 0.1);

  // The view is centred, so the image centre is the world point (50, 25): inside
  // the occluded block, as are its neighbours (cells tile with no seams).
  const int cx = png.width() / 2, cy = png.height() / 2;
  for (int d : {-3, -1, 0, 1, 3}) {
    EXPECT_TRUE(is_occluded_red(png.at(cx + d, cy))) << "dx " << d;
    EXPECT_TRUE(is_occluded_red(png.at(cx, cy + d))) << "dy " << d;
  }
  // World (85, 35) is empty. The margin makes the scale slightly below width/100
  // px per metre; the point is metres from anything drawn either way.
  const double px_per_m = png.width() / 100.0;
  const Rgb empty = png.at(static_cast<int>(cx + 35 * px_per_m), static_cast<int>(cy - 10 * px_per_m));
  EXPECT_TRUE(is_white(empty)) << empty.r << " " << empty.g << " " << empty.b;
}

TEST_F(Render, EmptyAndDegenerateInputsDoNotCrash) {
  const FrameScene empty;

  // A zero-size view is grown; the height is never below 200 px.
  const std::string point = file("point.png");
  write_frame_png(point, empty, View{{3, 3}, {3, 3}}, 400);
  const Png p(point);
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p.width(), 400);
  EXPECT_GE(p.height(), 200);

  // A very wide, flat view still gets 200 px.
  const std::string flat = file("flat.png");
  write_frame_png(flat, synthetic_scene(), View{{0, 0}, {500, 1}}, 800);
  const Png f(flat);
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f.height(), 200);

  // Corners given the wrong way round, and an empty scene around its sensor.
  EXPECT_NO_THROW(write_frame_png(file("swapped.png"), synthetic_scene(), View{{100, 50}, {0, 0}}, 300));
  EXPECT_NO_THROW(write_frame_png(file("empty.png"), empty, view_around(empty, 5), 300));
  EXPECT_TRUE(fs::exists(file("empty.png")));

  // Mismatched flag vectors and degenerate polygons are tolerated.
  FrameScene odd = synthetic_scene();
  odd.road_walkable.clear();
  odd.obstacle_visible.clear();
  odd.obstacles.push_back({{1, 1}});
  odd.road_polygons.push_back({});
  odd.occluded_cells.push_back(square(1e9, 1e9, 1));  // far outside the view
  EXPECT_NO_THROW(write_frame_png(file("odd.png"), odd, kSyntheticView, 300));
}

TEST_F(Render, FailuresNameThePath) {
  const std::string bad = file("no/such/dir/frame.png");
  try {
    write_frame_png(bad, synthetic_scene(), kSyntheticView, 300);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(write_frame_png(file("nan.png"), synthetic_scene(), View{{nan, 0}, {1, 1}}), std::runtime_error);
  EXPECT_THROW(write_frame_png(file("tiny.png"), synthetic_scene(), kSyntheticView, 0), std::runtime_error);
  EXPECT_THROW(write_line_plot_png(bad, "t", "x", "y", {0, 1}, {{"a", {0, 1}}}), std::runtime_error);
}

TEST(ViewAround, ClipsTheRoadToTheSensorBox) {
  FrameScene s;
  s.road_polygons = {box(0, 0, 200, 100)};
  s.ego_position = {50, 50};
  s.sensor_range_m = 20;
  View v = view_around(s, 5);
  EXPECT_DOUBLE_EQ(v.lo.x(), 25);
  EXPECT_DOUBLE_EQ(v.lo.y(), 25);
  EXPECT_DOUBLE_EQ(v.hi.x(), 75);
  EXPECT_DOUBLE_EQ(v.hi.y(), 75);

  // Near the road's edge only the road part remains.
  s.ego_position = {190, 10};
  v = view_around(s, 5);
  EXPECT_DOUBLE_EQ(v.lo.x(), 165);
  EXPECT_DOUBLE_EQ(v.lo.y(), 0);
  EXPECT_DOUBLE_EQ(v.hi.x(), 200);
  EXPECT_DOUBLE_EQ(v.hi.y(), 35);

  // Far from the road: the whole road.
  s.ego_position = {1000, 1000};
  v = view_around(s, 5);
  EXPECT_DOUBLE_EQ(v.lo.x(), 0);
  EXPECT_DOUBLE_EQ(v.hi.x(), 200);
  EXPECT_DOUBLE_EQ(v.hi.y(), 100);

  // No road: the sensor box.
  s.road_polygons.clear();
  v = view_around(s, 5);
  EXPECT_DOUBLE_EQ(v.lo.x(), 975);
  EXPECT_DOUBLE_EQ(v.hi.y(), 1025);
}

TEST_F(Render, LinePlotHasTheRequestedSize) {
  std::vector<double> x;
  Series occluded{"occluded area", {}}, visible{"visible area", {}}, lone{"lone point", {}};
  for (int i = 0; i < 50; ++i) {
    x.push_back(0.1 * i);
    occluded.y.push_back(800 - 5.0 * i + 40 * std::sin(0.3 * i));
    visible.y.push_back(i == 20 ? std::numeric_limits<double>::quiet_NaN() : 300 + 6.0 * i);
  }
  lone.y = {std::numeric_limits<double>::quiet_NaN(), 500};
  const std::string path = file("plot.png");
  write_line_plot_png(path, "occluded area per step", "time [s]", "area [m2]", x, {occluded, visible, lone}, 640, 360);
  const Png png(path);
  ASSERT_TRUE(png.ok());
  EXPECT_EQ(png.width(), 640);
  EXPECT_EQ(png.height(), 360);

  // Nothing to plot, or a constant: axes only, no crash.
  EXPECT_NO_THROW(write_line_plot_png(file("empty_plot.png"), "", "", "", {}, {}));
  EXPECT_NO_THROW(write_line_plot_png(file("flat_plot.png"), "flat", "x", "y", {1, 1}, {{"c", {0, 0}}}));
}

}  // namespace
}  // namespace umbra::render
