// Kernels of the reach model of occlusion tracking (docs/occlusion-tracking.md).
//
// Each cell of a lane grid holds a time budget b (s): a hidden road user could
// be at the cell's centre with b seconds of travel left; b >= 0 marks the cell
// occluded, kNoReach (-inf) says no hidden road user can be there. An update
// adds the elapsed time, then passes budgets from cell to cell paying the
// metric distance between their centres times a cost per metre (1 / speed,
// lowered by the lane's chamfer factor so that no path through the stencil
// costs more than the straight line). It is a max-plus chamfer distance
// transform (Borgefors, "Distance transformations in digital images", 1986)
// over the lane's curvilinear cell centres; the budgets carry each front's
// sub-cell remainder, so fronts do not drift over any number of updates.
//
// All functions work on one row of `cols` floats (row-major lane grids, cell
// centres as separate x and y rows); none allocates. Complexity O(cols) each,
// reach_pairs O(n).
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>

namespace umbra::kernels {

inline constexpr float kNoReach = -std::numeric_limits<float>::infinity();

// One stencil direction between two rows of one lane (same column count):
// for every c with c + offset in [0, cols),
//   dst[c] = max(dst[c], src[c + offset] - (cost0_s + cost1_s * c)),
// where cost0_s + cost1_s * c is the step's cost (s), a lower bound of its
// metric length times the cost per metre that is affine in c (the cell
// centres of a row lie evenly on a straight rung). Returns whether any dst
// value rose. src and dst must not overlap.
bool reach_from_row(const float* __restrict src, float* __restrict dst, int cols, int offset, float cost0_s,
                    float cost1_s);

// Along one row (lateral moves, step_s per column): v[c] = max over j of
// v[j] - |c - j| * step_s, by doubling (shifts 1, 2, 4, ... both ways:
// exact, as the cost is linear in the distance). scratch: cols floats.
// O(cols log cols). Returns whether any value rose.
bool reach_along_row(float* __restrict v, int cols, float step_s, float* __restrict scratch);

// Across a join of two lanes: dst[to[k]] = max(dst[to[k]], src[from[k]] -
// cost_s[k]) for k in [0, n). Returns whether any dst value rose.
bool reach_pairs(const float* src, float* dst, const std::int32_t* from, const std::int32_t* to, const float* cost_s,
                 std::size_t n);

// What a row holds: nothing reachable, every cell at `top` (the largest
// budget there can be, so the row cannot change), or anything else.
enum class RowKind : std::uint8_t { none, full, mixed };

// Budgets below floor_s become kNoReach (they cannot mark a cell again: a
// neighbour nearer the front carries the same front). Returns the row's kind
// against `top`.
RowKind reach_floor(float* v, int cols, float floor_s, float top);

// reach_floor's result, by whole vectors (the same bits and kind).
RowKind reach_floor_fused(float* v, int cols, float floor_s, float top);

// The sources of one sweep row: per stencil step its row (nullptr: outside
// the lane), column offset and affine cost (cost[2 s] + cost[2 s + 1] * c),
// then the lateral step's cost (s per column).
struct ReachSources {
  const float* const* row;
  const int* offset;
  const float* cost;
  int count;
  float lateral_s;
};
struct ReachRow {
  bool rose;  // a budget rose beyond what adding add_s gave it
  RowKind kind;
};

// One row of a sweep in one call: v += add_s, then reach_from_row from each
// source in order, reach_along_row, reach_floor; the same bits as those
// calls in that order. scratch: 2 * cols floats.
ReachRow reach_row(float* __restrict v, const ReachSources& in, int cols, float add_s, float floor_s, float top,
                   float* __restrict scratch);

// The sweeps' stencil: (rows back, column offset) of each step, the
// forward half of a 5x5 chamfer mask without the steps that a shorter pair
// of steps covers (Borgefors 1986). reach_sweep's costs come in this order.
inline constexpr int kChamferSteps = 7;
inline constexpr int kChamferStencil[kChamferSteps][2] = {{1, -2}, {1, -1}, {1, 0}, {1, 1}, {1, 2}, {2, -1}, {2, 1}};
// Per row: (cost0, cost1) per kChamferStencil step, then the lateral cost.
inline constexpr int kChamferCoefficients = 2 * kChamferSteps + 1;

// One sweep over a lane's rows. What it must be given:
struct ReachSweep {
  float* lane;                  // rows * cols budgets, row-major
  std::uint8_t* kind;           // per row its RowKind, read and updated
  const float* cost;            // row r's kChamferCoefficients at cost + r * cost_stride
  std::ptrdiff_t cost_stride;   // floats
  int rows, cols;               // cols >= 1
  int dir;                      // +1: rows in increasing order, -1: decreasing
  int visit;                    // rows to visit from the first, at most rows
  bool from_entry;              // a join raised the first row: stop at two quiet rows
  bool stale;                   // full rows' memory holds 0, not top: fill them
  float add_s, floor_s, top_s;  // as reach_row's add_s, floor_s and top
};
// Rows in order from the first (row 0 for dir +1, rows - 1 for -1); row r's
// stencil rows are r - k dir. A full row cannot change: filled with top_s
// when add_s > 0 or stale, else skipped. Whole sweep (not from_entry): a
// row that is empty with its stencil rows is skipped. From the entry: a row
// is redone while one of the two before it rose (the first always), and the
// sweep stops at a quiet row past the first. Every other row: reach_row
// with the stencil rows as sources, and its kind stored. The same bits as
// those reach_row calls. Rows of 8 to 32 columns stay in registers from row
// to row (a row's chain waits only for the row before, not for memory; 9 to
// 16 columns in one 16-float register on AVX-512 builds), and skipped rows
// are not read. Preconditions: a full row holds top_s in every
// cell unless add_s > 0 or stale (it is then filled); in a whole sweep, a
// row whose kind is none holds kNoReach in every cell (as reach_row and
// reach_finish_row leave them; a row raised since is marked mixed). A sweep
// from the entry skips full rows only, so its other rows may be raised.
// scratch: 2 * cols floats. O(visit * cols); allocates nothing.
void reach_sweep(const ReachSweep& s, float* __restrict scratch);

// Two sweeps over two different lanes (no array of one overlaps the
// other's), with the same bits as reach_sweep(a) and reach_sweep(b): where
// both lanes have 9 to 16 columns and the build has AVX-512, their rows in
// turn, so that one lane's row runs while the other's waits for the row
// before it (a sweep's rows form one dependent chain). scratch_a, scratch_b:
// 2 * cols floats each. O(a.visit * a.cols + b.visit * b.cols); allocates
// nothing.
void reach_sweep_pair(const ReachSweep& a, const ReachSweep& b, float* __restrict scratch_a,
                      float* __restrict scratch_b);
// Whether a lane of `cols` columns can take part in reach_sweep_pair's
// interleaving (both lanes must): 9 to 16 columns on an AVX-512 build.
bool reach_pair_interleaves(int cols);

// v[c] = value for c in [0, cols): by whole vectors (the last one ending at
// cols) where cols allows, without a library call per row (rows are short).
void reach_fill_row(float* v, int cols, float value);

// End of a step for one row: cells seen now (bit c of `visible`) lose their
// budget, the others keep at most 0 (reached); bit c of `occluded` is set
// where the cell is valid and its budget at least -mark_s (the reach comes
// that close to its centre). Returns the row's kind against 0.
RowKind reach_finish_row(float* v, const std::uint64_t* valid, const std::uint64_t* visible, int cols, float mark_s,
                         std::uint64_t* occluded);

}  // namespace umbra::kernels
