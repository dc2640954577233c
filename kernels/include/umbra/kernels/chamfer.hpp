// The loops of the disc model's per-row costs, built once per scenario
// (GridOcclusion::build_lane_costs, docs/occlusion-tracking.md "Disc
// model"): over one row of a lane grid whose cell centres are the flat
// arrays x, y (row-major, `cols` per row), vectorised across the row's
// cells. No allocation; O(columns) each.
#pragma once

namespace umbra::kernels {

// Directions into a cell for the chamfer factor: (rows back, column offset)
// of each source, the 7 stencil steps and the 2 lateral neighbours, in the
// order of their angles on a regular grid (from the neighbour at c + 1
// round to the one at c - 1).
inline constexpr int kGapDirections = 9;
inline constexpr int kGapSources[kGapDirections][2] = {{0, 1},  {1, 2},  {1, 1},  {2, 1}, {1, 0},
                                                       {2, -1}, {1, -1}, {1, -2}, {0, -1}};

// Per cell c in [c_begin, c_end) of row `row`: the gap key, 1 - cos of the
// widest angle between neighbouring directions (kGapSources, as vectors
// from source centre to cell centre), into key[c]. +infinity (no key: the
// caller's exact test decides) when a direction is zero or not finite, or
// when the directions are not in angle order as given: pseudo-angles from
// the straight step (rows back 1, offset 0) non-decreasing and each
// neighbouring pair turning by at most pi (cross product >= 0). Where it
// gives a key it is the one of sorting by pseudo-angle first, since that
// sort leaves the given order as it is.
// Preconditions: row >= 2, 2 <= c_begin, c_end <= cols - 2 (every source on
// the grid).
void gap_keys(const float* x, const float* y, int cols, int row, int c_begin, int c_end, double* key);

// The largest excess of an affine bound over a projection: max(0, max over
// i in [0, n) of a + b * (c0 + i) - ((x[i] - xs[i]) * nx + (y[i] - ys[i]) *
// ny)), where x, y are n cell centres of a row from column c0 on and xs, ys
// their sources' (the stencil step's, already offset). The amount by which
// a + b * c must be lowered to lie under every column's projection.
double affine_excess(const float* x, const float* y, const float* xs, const float* ys, int n, int c0, double nx,
                     double ny, double a, double b);

}  // namespace umbra::kernels
