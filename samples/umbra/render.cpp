// Cairo drawing behind render.hpp. Geometry is mapped to pixels by hand rather
// than through a Cairo transform, so line widths, dashes and text stay in pixels
// whatever the zoom.
#include "render.hpp"

#include "output_file.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <numbers>
#include <stdexcept>

#include <cairo.h>

#include "umbra/geometry.hpp"

namespace umbra::render {
namespace {

// ---------------------------------------------------------------- colours

struct Rgba {
  double r, g, b, a = 1.0;
};

constexpr double kByte = 255.0;

constexpr Rgba kWhite{1, 1, 1};
constexpr Rgba kBlack{0, 0, 0};
constexpr Rgba kRoad{0xbf / kByte, 0xbf / kByte, 0xbf / kByte};
constexpr Rgba kRoadWalkable{0xdc / kByte, 0xdc / kByte, 0xdc / kByte};
constexpr Rgba kRoadOutline{0x8c / kByte, 0x8c / kByte, 0x8c / kByte};
constexpr Rgba kVisibleCell{0.15, 0.75, 0.25, 0.40};
constexpr Rgba kOccludedCell{0.90, 0.10, 0.10, 0.50};
constexpr Rgba kRoute{0, 0, 0, 0.85};
constexpr Rgba kObstacleFill{0.15, 0.35, 0.90};
constexpr Rgba kObstacleOutline{0.05, 0.15, 0.50};
constexpr Rgba kHiddenObstacle{0.45, 0.45, 0.45};
constexpr Rgba kEgoFill{1.0, 0.55, 0.0};
constexpr Rgba kEgoOutline{0.45, 0.22, 0.0};
constexpr Rgba kSensorCircle{0.20, 0.20, 0.35, 0.80};
constexpr Rgba kPanel{1, 1, 1, 0.85};  // behind title and legend, so they read over anything
constexpr Rgba kPanelOutline{0.55, 0.55, 0.55};
constexpr Rgba kGrid{0.88, 0.88, 0.88};
constexpr Rgba kPhantom{0.85, 0.10, 0.75};
constexpr Rgba kTracked{0.45, 0.20, 0.70};
constexpr Rgba kRejected{0.35, 0.35, 0.35, 0.45};
constexpr Rgba kRisky{0.85, 0.15, 0.10, 0.55};
constexpr Rgba kChosen{0.0, 0.45, 0.15};
constexpr double kPredictionWidthPx = 1.2;
constexpr double kRejectedWidthPx = 0.8;
constexpr double kChosenWidthPx = 3.0;
constexpr double kAgentOutlineWidthPx = 2.0;

// Line plot colours, in the order series get them.
constexpr std::array<Rgba, 8> kSeriesPalette{{
    {0.85, 0.10, 0.10},  // red
    {0.10, 0.30, 0.85},  // blue
    {0.10, 0.60, 0.20},  // green
    {0.95, 0.55, 0.00},  // orange
    {0.55, 0.20, 0.70},  // purple
    {0.55, 0.35, 0.15},  // brown
    {0.00, 0.60, 0.60},  // teal
    {0.40, 0.40, 0.40},  // grey
}};

// ---------------------------------------------------------------- sizes (pixels unless named _m)

constexpr const char* kFontFace = "sans";
constexpr double kDash[] = {6.0, 4.0};        // on, off
constexpr double kLegendDash[] = {3.0, 2.0};  // shorter, or a small swatch shows a single dash
constexpr int kDashCount = 2;
constexpr double kHairlinePx = 1.0;  // panel outlines, grid, plot frame, ticks
constexpr double kFullTurn = 2 * std::numbers::pi;

// Frame.
constexpr int kMinFrameWidthPx = 64;
constexpr int kMinFrameHeightPx = 200;
constexpr int kMaxFrameAspect = 4;  // height at most this many widths (very tall views)
constexpr double kFrameMarginPx = 12;
constexpr double kMinViewSpanM = 1e-3;        // narrower view axes count as zero-size
constexpr double kDegenerateViewGrowM = 1.0;  // added on each side of a zero-size axis
constexpr double kRoadOutlineWidthPx = 0.75;
constexpr double kRouteWidthPx = 1.2;
constexpr double kObstacleOutlineWidthPx = 1.0;
constexpr double kHiddenObstacleWidthPx = 1.5;
constexpr double kEgoOutlineWidthPx = 1.0;
constexpr double kHeadingTickWidthPx = 2.0;
constexpr double kHeadingTickBeyondPx = 10;  // how far the tick sticks out of the ego's front
constexpr double kSensorCircleWidthPx = 1.0;
constexpr double kSensorMountRadiusPx = 3.0;  // a sensor's mount point: visible at any zoom, smaller than the ego box
constexpr double kTitleFontPx = 15;
constexpr double kPanelPaddingPx = 6;
constexpr double kLegendFontPx = 12;
constexpr double kLegendRowPx = 18;
constexpr double kLegendSwatchWPx = 16;
constexpr double kLegendSwatchHPx = 10;
constexpr double kLegendGapPx = 6;
constexpr double kScaleBarM = 10;
constexpr double kMaxScaleBarFraction = 0.4;  // of the image width; a closer zoom gets a shorter bar
constexpr double kScaleBarWidthPx = 2.5;
constexpr double kScaleBarEndTickPx = 4;
constexpr double kScaleBarFontPx = 12;

// Line plot.
constexpr int kMinPlotWidthPx = 160;
constexpr int kMinPlotHeightPx = 120;
constexpr double kPlotLeftPx = 72;  // room for y tick numbers and the y label
constexpr double kPlotRightPx = 24;
constexpr double kPlotTopPx = 40;     // room for the title
constexpr double kPlotBottomPx = 56;  // room for x tick numbers and the x label
constexpr double kPlotTitleFontPx = 16;
constexpr double kAxisLabelFontPx = 13;
constexpr double kTickFontPx = 11;
constexpr double kTickLenPx = 5;
constexpr double kTickLabelGapPx = 3;
constexpr double kAxisLabelGapPx = 6;
constexpr double kSeriesWidthPx = 2.0;
constexpr double kLoneDotRadiusPx = 2.5;  // a point with no finite neighbour, else invisible
constexpr double kPlotLegendSampleLenPx = 24;
constexpr int kXTargetTicks = 8;
constexpr int kYTargetTicks = 6;
constexpr int kMaxTicks = 100;             // guard against rounding producing endless loops
constexpr double kRelativeRangePad = 0.1;  // a constant series is shown +-10 % of its value
constexpr double kAbsoluteRangePad = 1.0;  // ... or +-1 when that value is 0
constexpr int kMaxFixedDecimals = 6;       // finer steps switch tick numbers to %g
constexpr double kMaxFixedMagnitude = 1e7;
constexpr double kTickRoundingEps = 1e-9;  // relative, for floor/ceil of tick positions

// ---------------------------------------------------------------- Cairo plumbing

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::runtime_error(path + ": " + what);
}

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextDeleter {
  void operator()(cairo_t* c) const { cairo_destroy(c); }
};

// An opaque RGB image and its drawing context, written to `path` on write().
class Canvas {
 public:
  Canvas(const std::string& path, int width_px, int height_px) : path_(path) {
    if (width_px <= 0 || height_px <= 0)
      fail(path_, "image size must be positive, got " + std::to_string(width_px) + "x" + std::to_string(height_px));
    surface_.reset(cairo_image_surface_create(CAIRO_FORMAT_RGB24, width_px, height_px));
    check(cairo_surface_status(surface_.get()), "cannot create the image");
    cr_.reset(cairo_create(surface_.get()));
    check(cairo_status(cr_.get()), "cannot create the drawing context");
  }

  cairo_t* cr() const { return cr_.get(); }

  void write() const {
    check(cairo_status(cr_.get()), "drawing failed");
    cairo_surface_flush(surface_.get());
    // Under a temporary name, renamed when complete (output_file.hpp).
    cli::write_atomically(path_, [&](const std::string& tmp) {
      check(cairo_surface_write_to_png(surface_.get(), tmp.c_str()), "cannot write the PNG");
    });
  }

 private:
  void check(cairo_status_t status, const char* what) const {
    if (status != CAIRO_STATUS_SUCCESS) fail(path_, std::string(what) + " (" + cairo_status_to_string(status) + ")");
  }

  std::string path_;
  // Declared in this order so the context goes before its surface.
  std::unique_ptr<cairo_surface_t, SurfaceDeleter> surface_;
  std::unique_ptr<cairo_t, ContextDeleter> cr_;
};

void set_colour(cairo_t* cr, const Rgba& c) { cairo_set_source_rgba(cr, c.r, c.g, c.b, c.a); }

void set_dashed(cairo_t* cr, bool dashed) { cairo_set_dash(cr, kDash, dashed ? kDashCount : 0, 0); }

void set_font(cairo_t* cr, double size_px, bool bold = false) {
  cairo_select_font_face(cr, kFontFace, CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size_px);
}

double text_width(cairo_t* cr, const std::string& text) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, text.c_str(), &e);
  return e.x_advance;
}

enum class HAlign { Left, Centre, Right };
enum class VAlign { Top, Middle, Bottom };

// Text anchored at (x, y). Vertical placement uses the font's ascent and descent
// rather than the string's ink, so labels of one row line up.
void show_text(cairo_t* cr, const std::string& text, double x, double y, HAlign h, VAlign v) {
  if (text.empty()) return;
  cairo_font_extents_t fe;
  cairo_font_extents(cr, &fe);
  const double w = text_width(cr, text);
  const double dx = h == HAlign::Left ? 0 : h == HAlign::Centre ? -w / 2 : -w;
  const double dy = v == VAlign::Top ? fe.ascent : v == VAlign::Middle ? (fe.ascent - fe.descent) / 2 : -fe.descent;
  cairo_move_to(cr, x + dx, y + dy);
  cairo_show_text(cr, text.c_str());
  cairo_new_path(cr);
}

void fill_panel(cairo_t* cr, double x, double y, double w, double h) {
  cairo_rectangle(cr, x, y, w, h);
  set_colour(cr, kPanel);
  cairo_fill_preserve(cr);
  set_colour(cr, kPanelOutline);
  cairo_set_line_width(cr, kHairlinePx);
  cairo_stroke(cr);
}

// ---------------------------------------------------------------- frame geometry

struct Px {
  double x, y;
};

// World metres to image pixels: one scale for both axes, world y up, the view
// centred in the image.
struct WorldToImage {
  View view;
  double scale = 1;  // pixels per metre
  double ox = 0;     // pixel of the view's left edge
  double oy = 0;     // pixel of the view's top edge

  Px operator()(const Vec2& p) const {
    return {ox + (p.x() - view.lo.x()) * scale, oy + (view.hi.y() - p.y()) * scale};
  }

  // Whether any part of the box [lo, hi] is in the view; false for non-finite boxes.
  bool overlaps(const Vec2& lo, const Vec2& hi) const {
    return hi.x() >= view.lo.x() && lo.x() <= view.hi.x() && hi.y() >= view.lo.y() && lo.y() <= view.hi.y();
  }
};

// Sorted corners, every axis at least kMinViewSpanM wide.
View normalised(const View& v, const std::string& path) {
  if (!v.lo.allFinite() || !v.hi.allFinite()) fail(path, "the view is not finite");
  View out{v.lo.cwiseMin(v.hi), v.lo.cwiseMax(v.hi)};
  for (int k = 0; k < 2; ++k) {
    if (out.hi[k] - out.lo[k] < kMinViewSpanM) {
      out.lo[k] -= kDegenerateViewGrowM;
      out.hi[k] += kDegenerateViewGrowM;
    }
  }
  return out;
}

int frame_height(const View& v, int width_px) {
  const double drawable = width_px - 2 * kFrameMarginPx;
  const double scale = drawable / (v.hi.x() - v.lo.x());
  const double h = std::ceil((v.hi.y() - v.lo.y()) * scale + 2 * kFrameMarginPx);
  const double max_h = std::max(kMinFrameHeightPx, kMaxFrameAspect * width_px);
  return static_cast<int>(std::clamp(h, static_cast<double>(kMinFrameHeightPx), max_h));
}

WorldToImage fit(const View& v, int width_px, int height_px) {
  const double vw = v.hi.x() - v.lo.x();
  const double vh = v.hi.y() - v.lo.y();
  WorldToImage m;
  m.view = v;
  m.scale = std::min((width_px - 2 * kFrameMarginPx) / vw, (height_px - 2 * kFrameMarginPx) / vh);
  m.ox = (width_px - vw * m.scale) / 2;
  m.oy = (height_px - vh * m.scale) / 2;
  return m;
}

void add_polygon(cairo_t* cr, const WorldToImage& map, const std::vector<Vec2>& pts) {
  bool started = false;
  int n = 0;
  for (const Vec2& p : pts) {
    if (!p.allFinite()) continue;
    const Px q = map(p);
    if (started) {
      cairo_line_to(cr, q.x, q.y);
    } else {
      cairo_move_to(cr, q.x, q.y);
      started = true;
    }
    ++n;
  }
  if (n >= 2) cairo_close_path(cr);
}

// All quads in the view into the current path. Each goes in counter-clockwise
// (world) order: with the non-zero fill rule, an overlapping pair of opposite
// orientation would otherwise cancel out and leave a hole.
void add_quads(cairo_t* cr, const WorldToImage& map, const std::vector<Quad>& quads) {
  for (const Quad& q : quads) {
    Vec2 lo = q.p[0], hi = q.p[0];
    for (const Vec2& p : q.p) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    if (!map.overlaps(lo, hi)) continue;  // also drops quads with a NaN corner
    double twice_area = 0;
    for (int i = 0; i < 4; ++i) {
      const Vec2& a = q.p[i];
      const Vec2& b = q.p[(i + 1) % 4];
      twice_area += a.x() * b.y() - b.x() * a.y();
    }
    const bool ccw = twice_area >= 0;
    for (int i = 0; i < 4; ++i) {
      const Px p = map(q.p[ccw ? i : 3 - i]);
      if (i == 0) cairo_move_to(cr, p.x, p.y);
      else cairo_line_to(cr, p.x, p.y);
    }
    cairo_close_path(cr);
  }
}

bool flag(const std::vector<bool>& flags, std::size_t i) { return i < flags.size() && flags[i]; }

// ---------------------------------------------------------------- frame layers

void draw_roads(cairo_t* cr, const WorldToImage& map, const FrameScene& s) {
  // Carriageway first, then the lighter walkable lanelets over it.
  for (const bool walkable : {false, true}) {
    for (std::size_t i = 0; i < s.road_polygons.size(); ++i)
      if (flag(s.road_walkable, i) == walkable) add_polygon(cr, map, s.road_polygons[i]);
    set_colour(cr, walkable ? kRoadWalkable : kRoad);
    cairo_fill(cr);
  }
  for (const auto& poly : s.road_polygons) add_polygon(cr, map, poly);
  set_colour(cr, kRoadOutline);
  cairo_set_line_width(cr, kRoadOutlineWidthPx);
  cairo_stroke(cr);
}

// One path and one fill per colour: frames carry 100k+ cells. No antialiasing, or
// the shared edges of neighbouring cells would show as seams.
void draw_cells(cairo_t* cr, const WorldToImage& map, const std::vector<Quad>& cells, const Rgba& colour) {
  if (cells.empty()) return;
  cairo_save(cr);
  cairo_set_antialias(cr, CAIRO_ANTIALIAS_NONE);
  add_quads(cr, map, cells);
  set_colour(cr, colour);
  cairo_fill(cr);
  cairo_restore(cr);
}

// Shells and holes in one path, filled even-odd, so holes stay empty.
void draw_rings(cairo_t* cr, const WorldToImage& map, const std::vector<std::vector<Vec2>>& rings, const Rgba& colour) {
  if (rings.empty()) return;
  cairo_save(cr);
  for (const auto& r : rings) add_polygon(cr, map, r);
  cairo_set_fill_rule(cr, CAIRO_FILL_RULE_EVEN_ODD);
  set_colour(cr, colour);
  cairo_fill(cr);
  cairo_restore(cr);
}

void draw_route(cairo_t* cr, const WorldToImage& map, const std::vector<Vec2>& route) {
  bool started = false;
  for (const Vec2& p : route) {
    if (!p.allFinite()) {
      started = false;  // a gap
      continue;
    }
    const Px q = map(p);
    if (started) {
      cairo_line_to(cr, q.x, q.y);
    } else {
      cairo_move_to(cr, q.x, q.y);
      started = true;
    }
  }
  cairo_save(cr);
  set_colour(cr, kRoute);
  cairo_set_line_width(cr, kRouteWidthPx);
  set_dashed(cr, true);
  cairo_stroke(cr);
  cairo_restore(cr);
}

void draw_obstacles(cairo_t* cr, const WorldToImage& map, const FrameScene& s) {
  cairo_save(cr);
  for (std::size_t i = 0; i < s.obstacles.size(); ++i) {
    add_polygon(cr, map, s.obstacles[i]);
    if (flag(s.obstacle_visible, i)) {
      set_colour(cr, kObstacleFill);
      cairo_fill_preserve(cr);
      set_colour(cr, kObstacleOutline);
      cairo_set_line_width(cr, kObstacleOutlineWidthPx);
      set_dashed(cr, false);
    } else {
      set_colour(cr, kHiddenObstacle);
      cairo_set_line_width(cr, kHiddenObstacleWidthPx);
      set_dashed(cr, true);
    }
    cairo_stroke(cr);
  }
  cairo_restore(cr);
}

void draw_ego(cairo_t* cr, const WorldToImage& map, const FrameScene& s) {
  if (!s.ego_position.allFinite() || !std::isfinite(s.ego_heading_rad)) return;
  const Vec2 forward(std::cos(s.ego_heading_rad), std::sin(s.ego_heading_rad));
  const Vec2 half_l = forward * (0.5 * s.ego_length_m);
  const Vec2& c = s.ego_position;
  const std::array<Vec2, 4> q = box_corners(c, s.ego_heading_rad, s.ego_length_m, s.ego_width_m);
  add_polygon(cr, map, {q.begin(), q.end()});
  set_colour(cr, kEgoFill);
  cairo_fill_preserve(cr);
  set_colour(cr, kEgoOutline);
  cairo_set_line_width(cr, kEgoOutlineWidthPx);
  cairo_stroke(cr);

  // From the centre through the front, sticking out a fixed number of pixels so
  // the heading reads at any zoom. Image y points down, hence the minus.
  const Px centre = map(c);
  const Px front = map(c + half_l);
  cairo_move_to(cr, centre.x, centre.y);
  cairo_line_to(cr, front.x + kHeadingTickBeyondPx * forward.x(), front.y - kHeadingTickBeyondPx * forward.y());
  set_colour(cr, kBlack);
  cairo_set_line_width(cr, kHeadingTickWidthPx);
  cairo_stroke(cr);
}

// One sensor's field: a circle at 360 deg, else the wedge (sides and arc); the
// mount point as a dot. Fields that are not finite are skipped.
void draw_sensor_field(cairo_t* cr, const WorldToImage& map, const FrameScene::SensorField& f) {
  if (!f.position.allFinite() || !std::isfinite(f.heading_rad) || !std::isfinite(f.range_m) || f.range_m <= 0 ||
      !std::isfinite(f.fov_deg))
    return;
  const Px c = map(f.position);
  const double r = f.range_m * map.scale;
  cairo_new_sub_path(cr);
  if (f.fov_deg >= 360.0) {
    cairo_arc(cr, c.x, c.y, r, 0, kFullTurn);
  } else {
    // Image y points down: a world bearing a is the image angle -a, so the
    // arc from heading - half to heading + half runs negatively.
    const double half = 0.5 * std::max(0.0, f.fov_deg) * M_PI / 180.0;
    cairo_move_to(cr, c.x, c.y);
    cairo_arc_negative(cr, c.x, c.y, r, -(f.heading_rad - half), -(f.heading_rad + half));
    cairo_close_path(cr);
  }
  set_colour(cr, kSensorCircle);
  cairo_set_line_width(cr, kSensorCircleWidthPx);
  cairo_stroke(cr);
  cairo_new_sub_path(cr);
  cairo_arc(cr, c.x, c.y, kSensorMountRadiusPx, 0, kFullTurn);
  cairo_fill(cr);
}

void draw_sensor_circle(cairo_t* cr, const WorldToImage& map, const FrameScene& s) {
  if (!s.sensors.empty()) {
    for (const FrameScene::SensorField& f : s.sensors) draw_sensor_field(cr, map, f);
    return;
  }
  if (!s.ego_position.allFinite() || !std::isfinite(s.sensor_range_m) || s.sensor_range_m <= 0) return;
  const Px c = map(s.ego_position);
  cairo_new_sub_path(cr);
  cairo_arc(cr, c.x, c.y, s.sensor_range_m * map.scale, 0, kFullTurn);
  set_colour(cr, kSensorCircle);
  cairo_set_line_width(cr, kSensorCircleWidthPx);
  cairo_stroke(cr);
}

void draw_title(cairo_t* cr, const std::string& title) {
  if (title.empty()) return;
  set_font(cr, kTitleFontPx, true);
  cairo_font_extents_t fe;
  cairo_font_extents(cr, &fe);
  const double x = kFrameMarginPx, y = kFrameMarginPx;
  fill_panel(cr, x, y, text_width(cr, title) + 2 * kPanelPaddingPx, fe.ascent + fe.descent + 2 * kPanelPaddingPx);
  set_colour(cr, kBlack);
  show_text(cr, title, x + kPanelPaddingPx, y + kPanelPaddingPx, HAlign::Left, VAlign::Top);
}

// Top right: one swatch per kind of thing drawn.
void stroke_polyline(cairo_t* cr, const WorldToImage& map, const std::vector<Vec2>& pts, Rgba colour, double width_px,
                     bool close = false) {
  if (pts.size() < 2) return;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Px q = map(pts[i]);
    if (i == 0) cairo_move_to(cr, q.x, q.y);
    else cairo_line_to(cr, q.x, q.y);
  }
  if (close) cairo_close_path(cr);
  set_colour(cr, colour);
  cairo_set_line_width(cr, width_px);
  cairo_stroke(cr);
}

void draw_trajectories(cairo_t* cr, const WorldToImage& map, const FrameScene& scene) {
  for (const auto& p : scene.rejected_paths) stroke_polyline(cr, map, p, kRejected, kRejectedWidthPx);
  for (const auto& p : scene.risky_paths) stroke_polyline(cr, map, p, kRisky, kRejectedWidthPx);
  stroke_polyline(cr, map, scene.chosen_path, kChosen, kChosenWidthPx);
}

void draw_agents(cairo_t* cr, const WorldToImage& map, const FrameScene& scene) {
  for (const FrameScene::Agent& a : scene.agents) {
    const Rgba c = a.phantom ? kPhantom : kTracked;
    for (const auto& p : a.predictions) stroke_polyline(cr, map, p, c, kPredictionWidthPx);
    stroke_polyline(cr, map, a.outline, c, kAgentOutlineWidthPx, true);
  }
}

// One row of the frame legend.
enum class Swatch { Fill, Outlined, Dashed };
struct LegendEntry {
  const char* label;
  Rgba fill;
  Rgba outline;
  Swatch kind;
};

void draw_frame_legend(cairo_t* cr, int width_px) {
  using Entry = LegendEntry;
  const Entry entries[] = {
      {"visible", kVisibleCell, kVisibleCell, Swatch::Fill},
      {"occluded", kOccludedCell, kOccludedCell, Swatch::Fill},
      {"ego", kEgoFill, kEgoOutline, Swatch::Outlined},
      {"obstacle", kObstacleFill, kObstacleOutline, Swatch::Outlined},
      {"hidden obstacle", kHiddenObstacle, kHiddenObstacle, Swatch::Dashed},
      {"phantom", kPhantom, kPhantom, Swatch::Dashed},
      {"tracked (unseen)", kTracked, kTracked, Swatch::Dashed},
      {"chosen trajectory", kChosen, kChosen, Swatch::Fill},
      {"too risky", kRisky, kRisky, Swatch::Fill},
      {"infeasible", kRejected, kRejected, Swatch::Fill},
  };
  set_font(cr, kLegendFontPx);
  double label_w = 0;
  for (const Entry& e : entries) label_w = std::max(label_w, text_width(cr, e.label));
  const double box_w = 2 * kPanelPaddingPx + kLegendSwatchWPx + kLegendGapPx + label_w;
  const double box_h = 2 * kPanelPaddingPx + kLegendRowPx * std::size(entries);
  const double x0 = width_px - kFrameMarginPx - box_w;
  const double y0 = kFrameMarginPx;
  fill_panel(cr, x0, y0, box_w, box_h);

  double row_y = y0 + kPanelPaddingPx;
  for (const Entry& e : entries) {
    const double sx = x0 + kPanelPaddingPx;
    const double sy = row_y + (kLegendRowPx - kLegendSwatchHPx) / 2;
    cairo_rectangle(cr, sx, sy, kLegendSwatchWPx, kLegendSwatchHPx);
    if (e.kind == Swatch::Dashed) {
      set_colour(cr, e.outline);
      cairo_set_line_width(cr, kHiddenObstacleWidthPx);
      cairo_save(cr);
      cairo_set_dash(cr, kLegendDash, kDashCount, 0);
      cairo_stroke(cr);
      cairo_restore(cr);
    } else {
      set_colour(cr, e.fill);
      if (e.kind == Swatch::Outlined) {
        cairo_fill_preserve(cr);
        set_colour(cr, e.outline);
        cairo_set_line_width(cr, kHairlinePx);
        cairo_stroke(cr);
      } else {
        cairo_fill(cr);
      }
    }
    set_colour(cr, kBlack);
    show_text(cr, e.label, sx + kLegendSwatchWPx + kLegendGapPx, row_y + kLegendRowPx / 2, HAlign::Left,
              VAlign::Middle);
    row_y += kLegendRowPx;
  }
}

// Bottom left: a kScaleBarM bar with end ticks and its length above it. When
// zoomed in so far that it would not fit, the longest 5-2-1 x 10^k metres that does.
void draw_scale_bar(cairo_t* cr, const WorldToImage& map, int width_px, int height_px) {
  const double max_len = kMaxScaleBarFraction * width_px;
  double metres = kScaleBarM;
  for (int i = 0; metres * map.scale > max_len && i < kMaxTicks; ++i) {
    const double mantissa = metres / std::pow(10.0, std::floor(std::log10(metres) + kTickRoundingEps));
    metres *= mantissa > 3 ? 0.4 : 0.5;  // 10 -> 5 -> 2 -> 1 -> 0.5 ...
  }
  const double len = metres * map.scale;
  const double x0 = kFrameMarginPx + kPanelPaddingPx;
  const double y = height_px - kFrameMarginPx - kPanelPaddingPx;
  set_colour(cr, kBlack);
  cairo_set_line_width(cr, kScaleBarWidthPx);
  cairo_move_to(cr, x0, y);
  cairo_line_to(cr, x0 + len, y);
  for (const double x : {x0, x0 + len}) {
    cairo_move_to(cr, x, y - kScaleBarEndTickPx);
    cairo_line_to(cr, x, y + kScaleBarEndTickPx);
  }
  cairo_stroke(cr);
  set_font(cr, kScaleBarFontPx);
  char label[32];
  std::snprintf(label, sizeof label, "%g m", metres);
  show_text(cr, label, x0 + len / 2, y - kScaleBarEndTickPx - kTickLabelGapPx, HAlign::Centre, VAlign::Bottom);
}

// ---------------------------------------------------------------- plot helpers

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return lo > hi; }
};

// A range wide enough to draw: [0, 1] when empty, padded when a single value.
Range drawable(Range r) {
  if (r.empty()) return {0, 1};
  if (r.hi - r.lo <= 0) {
    const double pad = r.lo != 0 ? kRelativeRangePad * std::abs(r.lo) : kAbsoluteRangePad;
    r.lo -= pad;
    r.hi += pad;
  }
  return r;
}

struct Ticks {
  double lo, hi, step;  // the axis runs from lo to hi, both multiples of step
};

// A 1-2-5 step giving about `target` intervals over r, and r widened to multiples of it.
Ticks nice_ticks(const Range& r, int target) {
  const double raw = (r.hi - r.lo) / target;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double norm = raw / magnitude;
  // Thresholds halfway (geometrically) between the 1-2-5-10 steps.
  const double step = (norm < 1.5 ? 1 : norm < 3 ? 2 : norm < 7 ? 5 : 10) * magnitude;
  return {std::floor(r.lo / step + kTickRoundingEps) * step, std::ceil(r.hi / step - kTickRoundingEps) * step, step};
}

std::vector<double> tick_values(const Ticks& t) {
  std::vector<double> out;
  for (int i = 0; i <= kMaxTicks; ++i) {
    const double v = t.lo + i * t.step;  // multiply, not accumulate, to avoid drift
    if (v > t.hi + t.step * kTickRoundingEps) break;
    out.push_back(std::abs(v) < t.step * kTickRoundingEps ? 0.0 : v);  // no "-0"
  }
  return out;
}

std::string format_tick(double v, double step) {
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + kTickRoundingEps)));
  char buf[48];
  if (decimals > kMaxFixedDecimals || std::abs(v) >= kMaxFixedMagnitude) std::snprintf(buf, sizeof buf, "%g", v);
  else std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

const Rgba& series_colour(std::size_t i) { return kSeriesPalette[i % kSeriesPalette.size()]; }
bool series_dashed(std::size_t i) { return i % 2 == 1; }

// The plot area in pixels and the data-to-pixel mapping inside it.
struct PlotArea {
  double x0, y0, x1, y1;  // left, top, right, bottom
  Ticks xt, yt;
  double px(double x) const { return x0 + (x - xt.lo) / (xt.hi - xt.lo) * (x1 - x0); }
  double py(double y) const { return y1 - (y - yt.lo) / (yt.hi - yt.lo) * (y1 - y0); }
};

void draw_axes(cairo_t* cr, const PlotArea& a, const std::string& x_label, const std::string& y_label) {
  const std::vector<double> xs = tick_values(a.xt);
  const std::vector<double> ys = tick_values(a.yt);

  // Grid, then the frame over it.
  set_colour(cr, kGrid);
  cairo_set_line_width(cr, kHairlinePx);
  for (const double x : xs) {
    cairo_move_to(cr, a.px(x), a.y0);
    cairo_line_to(cr, a.px(x), a.y1);
  }
  for (const double y : ys) {
    cairo_move_to(cr, a.x0, a.py(y));
    cairo_line_to(cr, a.x1, a.py(y));
  }
  cairo_stroke(cr);
  set_colour(cr, kBlack);
  cairo_rectangle(cr, a.x0, a.y0, a.x1 - a.x0, a.y1 - a.y0);
  cairo_stroke(cr);

  // Ticks and their numbers.
  set_font(cr, kTickFontPx);
  for (const double x : xs) {
    cairo_move_to(cr, a.px(x), a.y1);
    cairo_line_to(cr, a.px(x), a.y1 + kTickLenPx);
    cairo_stroke(cr);
    show_text(cr, format_tick(x, a.xt.step), a.px(x), a.y1 + kTickLenPx + kTickLabelGapPx, HAlign::Centre, VAlign::Top);
  }
  double widest_y_number = 0;
  for (const double y : ys) {
    cairo_move_to(cr, a.x0 - kTickLenPx, a.py(y));
    cairo_line_to(cr, a.x0, a.py(y));
    cairo_stroke(cr);
    const std::string label = format_tick(y, a.yt.step);
    widest_y_number = std::max(widest_y_number, text_width(cr, label));
    show_text(cr, label, a.x0 - kTickLenPx - kTickLabelGapPx, a.py(y), HAlign::Right, VAlign::Middle);
  }
  cairo_font_extents_t tick_fe;
  cairo_font_extents(cr, &tick_fe);

  // Axis labels: x below the numbers, y rotated left of them.
  set_font(cr, kAxisLabelFontPx);
  show_text(cr, x_label, (a.x0 + a.x1) / 2,
            a.y1 + kTickLenPx + kTickLabelGapPx + tick_fe.ascent + tick_fe.descent + kAxisLabelGapPx, HAlign::Centre,
            VAlign::Top);
  const double y_label_x =
      std::max(kAxisLabelGapPx, a.x0 - kTickLenPx - kTickLabelGapPx - widest_y_number - kAxisLabelGapPx);
  cairo_save(cr);
  cairo_translate(cr, y_label_x, (a.y0 + a.y1) / 2);
  cairo_rotate(cr, -std::numbers::pi / 2);
  show_text(cr, y_label, 0, 0, HAlign::Centre, VAlign::Bottom);
  cairo_restore(cr);
}

void draw_series(cairo_t* cr, const PlotArea& a, const std::vector<double>& x, const std::vector<Series>& series) {
  cairo_save(cr);
  cairo_rectangle(cr, a.x0, a.y0, a.x1 - a.x0, a.y1 - a.y0);
  cairo_clip(cr);
  cairo_set_line_width(cr, kSeriesWidthPx);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  for (std::size_t s = 0; s < series.size(); ++s) {
    const std::vector<double>& y = series[s].y;
    const std::size_t n = std::min(x.size(), y.size());
    set_colour(cr, series_colour(s));
    set_dashed(cr, series_dashed(s));
    std::vector<Px> lone;  // points whose run has length 1
    std::size_t run = 0;
    Px last{};
    for (std::size_t i = 0; i <= n; ++i) {
      const bool ok = i < n && std::isfinite(x[i]) && std::isfinite(y[i]);
      if (!ok) {
        if (run == 1) lone.push_back(last);
        run = 0;
        continue;
      }
      last = {a.px(x[i]), a.py(y[i])};
      if (run++ == 0) cairo_move_to(cr, last.x, last.y);
      else cairo_line_to(cr, last.x, last.y);
    }
    cairo_stroke(cr);
    for (const Px& p : lone) {
      cairo_new_sub_path(cr);
      cairo_arc(cr, p.x, p.y, kLoneDotRadiusPx, 0, kFullTurn);
    }
    cairo_fill(cr);
  }
  cairo_restore(cr);
}

// Top right inside the plot area: a line sample and the label of each series.
void draw_plot_legend(cairo_t* cr, const PlotArea& a, const std::vector<Series>& series) {
  if (series.empty()) return;
  set_font(cr, kLegendFontPx);
  double label_w = 0;
  for (const Series& s : series) label_w = std::max(label_w, text_width(cr, s.label));
  const double box_w = 2 * kPanelPaddingPx + kPlotLegendSampleLenPx + kLegendGapPx + label_w;
  const double box_h = 2 * kPanelPaddingPx + kLegendRowPx * series.size();
  const double x0 = a.x1 - kPanelPaddingPx - box_w;
  const double y0 = a.y0 + kPanelPaddingPx;
  fill_panel(cr, x0, y0, box_w, box_h);
  for (std::size_t i = 0; i < series.size(); ++i) {
    const double cy = y0 + kPanelPaddingPx + kLegendRowPx * (i + 0.5);
    const double sx = x0 + kPanelPaddingPx;
    cairo_save(cr);
    set_colour(cr, series_colour(i));
    set_dashed(cr, series_dashed(i));
    cairo_set_line_width(cr, kSeriesWidthPx);
    cairo_move_to(cr, sx, cy);
    cairo_line_to(cr, sx + kPlotLegendSampleLenPx, cy);
    cairo_stroke(cr);
    cairo_restore(cr);
    set_colour(cr, kBlack);
    show_text(cr, series[i].label, sx + kPlotLegendSampleLenPx + kLegendGapPx, cy, HAlign::Left, VAlign::Middle);
  }
}

}  // namespace

// ---------------------------------------------------------------- public

View view_around(const FrameScene& s, double margin_m) {
  Range rx, ry;
  for (const auto& poly : s.road_polygons) {
    for (const Vec2& p : poly) {
      if (!p.allFinite()) continue;
      rx.add(p.x());
      ry.add(p.y());
    }
  }
  const bool have_road = !rx.empty() && !ry.empty();
  const View road{{rx.lo, ry.lo}, {rx.hi, ry.hi}};

  const bool have_sensor = s.ego_position.allFinite() && std::isfinite(s.sensor_range_m) && std::isfinite(margin_m);
  if (!have_sensor) return have_road ? road : View{{0, 0}, {0, 0}};  // write_frame_png grows a zero-size view
  double reach = std::max(0.0, s.sensor_range_m);
  for (const FrameScene::SensorField& f : s.sensors)
    if (f.position.allFinite() && std::isfinite(f.range_m))
      reach = std::max(reach, (f.position - s.ego_position).norm() + f.range_m);
  const double half = std::max(0.0, reach + margin_m);
  const View sensor{s.ego_position - Vec2(half, half), s.ego_position + Vec2(half, half)};
  if (!have_road) return sensor;

  const View cut{road.lo.cwiseMax(sensor.lo), road.hi.cwiseMin(sensor.hi)};
  const bool empty = cut.lo.x() > cut.hi.x() || cut.lo.y() > cut.hi.y();
  return empty ? road : cut;
}

void write_frame_png(const std::string& path, const FrameScene& scene, const View& view, int width_px) {
  if (width_px < kMinFrameWidthPx)
    fail(path,
         "frame width must be at least " + std::to_string(kMinFrameWidthPx) + " px, got " + std::to_string(width_px));
  const View v = normalised(view, path);
  const int height_px = frame_height(v, width_px);
  const WorldToImage map = fit(v, width_px, height_px);

  Canvas canvas(path, width_px, height_px);
  cairo_t* cr = canvas.cr();
  set_colour(cr, kWhite);
  cairo_paint(cr);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);

  draw_roads(cr, map, scene);
  draw_cells(cr, map, scene.visible_cells, kVisibleCell);
  draw_cells(cr, map, scene.occluded_cells, kOccludedCell);
  draw_rings(cr, map, scene.visible_rings, kVisibleCell);
  draw_rings(cr, map, scene.occluded_rings, kOccludedCell);
  draw_route(cr, map, scene.route);
  draw_trajectories(cr, map, scene);
  draw_obstacles(cr, map, scene);
  draw_agents(cr, map, scene);
  draw_ego(cr, map, scene);
  draw_sensor_circle(cr, map, scene);
  draw_title(cr, scene.title);
  draw_frame_legend(cr, width_px);
  draw_scale_bar(cr, map, width_px, height_px);
  canvas.write();
}

void write_line_plot_png(const std::string& path, const std::string& title, const std::string& x_label,
                         const std::string& y_label, const std::vector<double>& x, const std::vector<Series>& series,
                         int width_px, int height_px) {
  if (width_px < kMinPlotWidthPx || height_px < kMinPlotHeightPx)
    fail(path, "plot size must be at least " + std::to_string(kMinPlotWidthPx) + "x" +
                   std::to_string(kMinPlotHeightPx) + " px, got " + std::to_string(width_px) + "x" +
                   std::to_string(height_px));

  // Ranges over the points that will be drawn: finite pairs within x's length.
  Range rx, ry;
  for (const double v : x) rx.add(v);
  for (const Series& s : series) {
    const std::size_t n = std::min(x.size(), s.y.size());
    for (std::size_t i = 0; i < n; ++i)
      if (std::isfinite(x[i])) ry.add(s.y[i]);
  }
  PlotArea area{kPlotLeftPx,
                kPlotTopPx,
                width_px - kPlotRightPx,
                height_px - kPlotBottomPx,
                nice_ticks(drawable(rx), kXTargetTicks),
                nice_ticks(drawable(ry), kYTargetTicks)};

  Canvas canvas(path, width_px, height_px);
  cairo_t* cr = canvas.cr();
  set_colour(cr, kWhite);
  cairo_paint(cr);

  draw_axes(cr, area, x_label, y_label);
  draw_series(cr, area, x, series);
  draw_plot_legend(cr, area, series);
  set_font(cr, kPlotTitleFontPx, true);
  set_colour(cr, kBlack);
  show_text(cr, title, width_px / 2.0, kPlotTopPx / 2, HAlign::Centre, VAlign::Middle);
  canvas.write();
}

void write_bar_chart_png(const std::string& path, const std::string& title, const std::string& x_label,
                         const std::string& y_label, const std::vector<double>& x, const std::vector<double>& y,
                         double bar_width, const std::vector<std::string>& labels, int width_px, int height_px) {
  if (width_px < kMinPlotWidthPx || height_px < kMinPlotHeightPx)
    fail(path, "plot size must be at least " + std::to_string(kMinPlotWidthPx) + "x" +
                   std::to_string(kMinPlotHeightPx) + " px");
  Range rx, ry;
  ry.add(0);
  const std::size_t n = std::min(x.size(), y.size());
  for (std::size_t i = 0; i < n; ++i) {
    rx.add(x[i] - 0.5 * bar_width);
    rx.add(x[i] + 0.5 * bar_width);
    ry.add(y[i]);
  }
  PlotArea area{kPlotLeftPx,
                kPlotTopPx,
                width_px - kPlotRightPx,
                height_px - kPlotBottomPx,
                nice_ticks(drawable(rx), kXTargetTicks),
                nice_ticks(drawable(ry), kYTargetTicks)};
  Canvas canvas(path, width_px, height_px);
  cairo_t* cr = canvas.cr();
  set_colour(cr, kWhite);
  cairo_paint(cr);
  draw_axes(cr, area, x_label, y_label);
  set_font(cr, kTickFontPx);
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i])) continue;
    const double left = area.px(x[i] - 0.5 * bar_width), right = area.px(x[i] + 0.5 * bar_width);
    set_colour(cr, series_colour(0));
    cairo_rectangle(cr, left, area.py(y[i]), right - left, area.py(0) - area.py(y[i]));
    cairo_fill(cr);
    set_colour(cr, kBlack);
    if (i < labels.size())
      show_text(cr, labels[i], 0.5 * (left + right), area.py(y[i]) - kTickLabelGapPx, HAlign::Centre, VAlign::Bottom);
  }
  set_font(cr, kPlotTitleFontPx, true);
  set_colour(cr, kBlack);
  show_text(cr, title, width_px / 2.0, kPlotTopPx / 2, HAlign::Centre, VAlign::Middle);
  canvas.write();
}

}  // namespace umbra::render
