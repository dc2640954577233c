// PNG pictures for `umbra run`: one frame of what the engine saw (road, visible
// and occluded cells, obstacles, ego, sensor range) and simple line plots of
// per-step metrics. Drawn with Cairo; this header keeps Cairo out of its users.
// World units are metres; the world y axis points up in the image.
#pragma once

#include <string>
#include <vector>

#include "umbra/scenario.hpp"

namespace umbra::render {

// A grid cell (or any convex quadrilateral) in world coordinates.
struct Quad {
  Vec2 p[4];
};

// Everything one frame shows, in world coordinates. Flags missing from
// road_walkable / obstacle_visible count as false (carriageway, hidden).
struct FrameScene {
  std::vector<std::vector<Vec2>> road_polygons;  // lanelet outlines (closed implicitly)
  std::vector<bool> road_walkable;               // same size: sidewalk/crosswalk drawn lighter
  std::vector<std::vector<Vec2>> obstacles;      // outlines in world coords (circles given as polygons)
  std::vector<bool> obstacle_visible;  // same size: visible ones drawn solid blue, hidden ones dashed grey outline
  std::vector<Quad> visible_cells;     // drawn translucent green
  std::vector<Quad> occluded_cells;    // drawn translucent red
  // Areas as rings (shells and holes, filled even-odd), e.g. the polygon
  // variant's visible and occluded areas: same colours as the cells.
  std::vector<std::vector<Vec2>> visible_rings;
  std::vector<std::vector<Vec2>> occluded_rings;
  std::vector<Vec2> route;  // reference path polyline, thin dashed black
  // Phantoms (magenta) and obstacles tracked out of sight (purple): outline
  // and the mean paths of their predictions (thin lines).
  struct Agent {
    std::vector<Vec2> outline;
    std::vector<std::vector<Vec2>> predictions;
    bool phantom = true;
  };
  std::vector<Agent> agents;
  std::vector<std::vector<Vec2>> rejected_paths;  // candidates that fail the planner's checks: thin grey
  std::vector<std::vector<Vec2>> risky_paths;     // feasible candidates rejected by the risk check: thin red
  std::vector<Vec2> chosen_path;                  // the trajectory driven: thick dark green
  Vec2 ego_position{0, 0};                        // centre of the ego box
  double ego_heading_rad = 0;                     // CCW from +x
  double ego_length_m = 4.5;
  double ego_width_m = 1.8;    // ego box, orange, with heading tick
  double sensor_range_m = 60;  // thin circle around the ego (when `sensors` is empty); the view's reach
  // Each sensor's field: its range arc and, below 360 deg, the wedge's sides
  // (thin), and its mount point (a dot). When not empty, drawn instead of the
  // sensor_range_m circle.
  struct SensorField {
    Vec2 position{0, 0};  // mount point, world
    double heading_rad = 0;
    double range_m = 60;
    double fov_deg = 360;
  };
  std::vector<SensorField> sensors;
  std::string title;  // top-left text, e.g. "step 12  t=1.2 s  occluded 812 m2"
};

// The world rectangle to show (metres). The picture keeps its aspect ratio and
// fits it into the image with a small margin.
struct View {
  Vec2 lo, hi;
};

// The bounding box of the road polygons intersected with the box of the sensor
// circle around the ego (radius sensor_range_m, or what covers every sensor
// field when `sensors` is not empty) grown by margin_m, so a frame zooms onto what the sensor
// covers. When the two do not overlap, the road bounding box; when there is no
// road, the sensor box. A negative margin_m shrinks the sensor box.
View view_around(const FrameScene& s, double margin_m);

// Writes a PNG of width_px (height from the view's aspect ratio, at least 200 px).
// A zero-size view is grown by 1 m on each side. Throws std::runtime_error with the path on failure.
void write_frame_png(const std::string& path, const FrameScene& scene, const View& view, int width_px = 1200);

// One line of a plot. Colours are assigned in order (red, blue, green, ...);
// every second series (the second, fourth, ...) is dashed.
struct Series {
  std::string label;
  std::vector<double> y;
};

// A line plot (x shared by all series) with axes, ticks with numbers, axis labels,
// a legend and a title. PNG size width_px x height_px. A series shorter than x is
// drawn as far as it goes; non-finite values break its line.
// Throws std::runtime_error with the path on failure.
void write_line_plot_png(const std::string& path, const std::string& title, const std::string& x_label,
                         const std::string& y_label, const std::vector<double>& x, const std::vector<Series>& series,
                         int width_px = 900, int height_px = 500);

// A bar chart: bar i centred at x[i], height y[i], bar_width wide (in x
// units), with labels[i] (when given) above it; axes and ticks as the line
// plot's, y from 0. Throws std::runtime_error with the path on failure.
void write_bar_chart_png(const std::string& path, const std::string& title, const std::string& x_label,
                         const std::string& y_label, const std::vector<double>& x, const std::vector<double>& y,
                         double bar_width, const std::vector<std::string>& labels = {}, int width_px = 900,
                         int height_px = 500);

}  // namespace umbra::render
