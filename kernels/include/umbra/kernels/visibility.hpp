// Visibility kernels: a polar depth buffer around the sensor, filled with
// occluder edges and circles, then tested per cell. Plain functions over flat
// arrays; no allocation, no I/O.
//
// Bins are uniform in the "diamond angle" p in [0, 4), a monotone stand-in for
// the bearing that costs one division instead of an atan2. Since
// d(bearing)/dp lies in [1, 2], a bin spans at most 8/B radians; bins_for()
// picks B so that this arc at the sensor range is below a given width.
#pragma once

#include <cstdint>
#include <span>

namespace umbra::kernels {

struct PolarView {
  float sx = 0, sy = 0;     // sensor position (same frame as the cells)
  int bins = 0;             // number of angular bins
  float range_m = 60;       // sensor range
  float hx = 1, hy = 0;     // unit heading of the sensor
  float cos_half_fov = -2;  // cells with cos(bearing - heading) < this are outside (< -1: 360 deg)
};

// Smallest bin count so that a bin's arc at range_m is at most max_width_m.
int bins_for(float range_m, float max_width_m);

// Diamond angle of (dx, dy) in [0, 4), monotone in the bearing.
inline float diamond_angle(float dx, float dy) {
  const float ax = dx < 0 ? -dx : dx, ay = dy < 0 ? -dy : dy;
  const float sum = ax + ay;
  // Upper half: 1 - x/(|x|+|y|) in [0, 2]; lower half: 3 + x/(|x|+|y|) in [2, 4).
  const float u = sum > 0 ? dx / sum : 1.0f;
  return dy >= 0 ? 1.0f - u : 3.0f + u;
}

// Fill all bins with "no occluder" (depth beyond range).
void depth_clear(std::span<float> depth2, const PolarView& v);

// Lower the depth (squared distance) of every bin the segment a-b spans to
// the segment's minimum distance within that bin; `owner` (may be empty)
// receives `id` where this segment became the nearest.
void depth_add_segment(std::span<float> depth2, std::span<std::int32_t> owner, const PolarView& v, float ax, float ay,
                       float bx, float by, std::int32_t id);
// The same for a circle (centre, radius); a sensor inside it blocks all bins.
void depth_add_circle(std::span<float> depth2, std::span<std::int32_t> owner, const PolarView& v, float cx, float cy,
                      float r, std::int32_t id);

// True when some part of segment a-b is visible: within range and field of
// view and not behind the depth of its bin (the segment's own depth counts as
// visible, so an occluder sees itself).
bool segment_visible(std::span<const float> depth2, const PolarView& v, float ax, float ay, float bx, float by);
bool circle_visible(std::span<const float> depth2, const PolarView& v, float cx, float cy, float r);

// True when every point of the circle is in view: within range and field of
// view and nearer than its bin's depth (conservative: a circle near the edge
// of that may be reported not in view). False when the sensor lies inside it.
bool circle_in_view(std::span<const float> depth2, const PolarView& v, float cx, float cy, float r);

// The cell test of visibility_cells() for one point: in range, in the field
// of view and nearer than its bin's depth.
bool point_visible(std::span<const float> depth2, const PolarView& v, float x, float y);

// Per cell centre (cx, cy), rows x cols row-major: visible bit (in range, in
// field of view, nearer than the bin's depth) and in-range bit, written into
// row-major bitsets with `words` 64-bit words per row (bits past cols zero).
// Cost: O(rows * cols), one division and one gather per cell.
void visibility_cells(const PolarView& v, std::span<const float> depth2, const float* cx, const float* cy, int rows,
                      int cols, int words, std::uint64_t* visible, std::uint64_t* in_range);

}  // namespace umbra::kernels
