#include <algorithm>
#include <bit>
#include <cmath>

#include "grid_threads.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/kernels/bitgrid.hpp"
#include "umbra/kernels/reach.hpp"

namespace umbra {
namespace {
using u64 = std::uint64_t;
}  // namespace

// Step 3: the tracked occluded set. Without tracking or history it is what is
// not visible; on an update step it grows by the tracking model; otherwise it
// only loses what is seen now. Then map-border inflow, and on update steps
// the re-initialisation of empty sets (cfg_.reinit).
void GridOcclusion::update_tracking(int step) {
  const bool update = tracking_update_due(step);
  if (!cfg_.tracking || !initialised_) {
    init_from_not_visible();
    initialised_ = true;
    last_update_step_ = step;
    return;
  }
  // The disc model takes the elapsed time from the step numbers (a replay
  // that skips steps grows by the time that passed); along_s keeps its
  // fixed update_every * cadence_steps * dt (its buffers are sized for it).
  double dt = dt_s_ * cfg_.update_every * cfg_.cadence_steps;
  if (update && disc_ && step > last_update_step_) dt = dt_s_ * (step - last_update_step_);
  if (update) last_update_step_ = step;
  // The map's edge is hidden all the time: at an update it is a source (its
  // entry rows hidden when the update starts), after it a hidden place.
  if (update) add_inflow();
  if (disc_) {
    if (update) reach_update(dt);
    add_inflow();
    for_lanes(threads_->arena, grids_.size(), parallel(), [&](std::size_t i) { reach_finish(i); });
    full_stale_ = true;
  } else {
    if (update) propagate(dt);
    else kernels::and_not_and(occluded_.data(), visible_.data(), valid_.data(), occluded_.size());
    add_inflow();
  }
  if (update && cfg_.min_area_m2 > 0) drop_small_pieces();
  if (update) reinit_empty();
}

// Occluded = valid and not visible now (step 0, tracking off, a reset); the
// disc model's budgets start at 0 there.
void GridOcclusion::init_from_not_visible() {
  for (std::size_t w = 0; w < occluded_.size(); ++w) occluded_[w] = valid_[w] & ~visible_[w];
  if (disc_) reach_init();
}

// Inflow (cfg_.inflow): the open ends' rows hold hidden road users again
// unless seen now (the disc model's finish then removes the visible cells).
void GridOcclusion::add_inflow() {
  if (!cfg_.inflow) return;
  for (std::size_t i = 0; i < grids_.size(); ++i) {
    const LaneGrid& g = grids_[i];
    const ReachLane& rl = reach_lanes_[i];
    for (int end = 0; end < 2; ++end) {
      if (!(end == 0 ? rl.open_start : rl.open_end)) continue;
      const int r = end == 0 ? 0 : g.rows - 1;
      const std::size_t w0 = g.word0 + static_cast<std::size_t>(r) * g.words;
      for (int w = 0; w < g.words; ++w) occluded_[w0 + w] |= valid_[w0 + w] & ~visible_[w0 + w];
      if (!disc_) continue;
      float* v = reach_.data() + g.cell0 + static_cast<std::size_t>(r) * g.cols;
      std::uint8_t& kind = kind_[row0_[i] + static_cast<std::size_t>(r)];
      if (full_stale_ && kind == static_cast<std::uint8_t>(kernels::RowKind::full))
        kernels::reach_fill_row(v, g.cols, 0.0f);  // its true budgets
      for (int c = 0; c < g.cols; ++c) v[c] = std::max(v[c], 0.0f);
      // Its kind is stale now: a mixed row is always swept (and reclassified).
      kind = static_cast<std::uint8_t>(kernels::RowKind::mixed);
    }
  }
}

// Re-initialisation (cfg_.reinit): a lanelet whose tracked set is empty, or
// with "global" the whole road when every set is, restarts from not visible.
void GridOcclusion::reinit_empty() {
  if (cfg_.reinit == "none") return;
  auto empty = [&](const LaneGrid& g) {
    const u64* o = occluded_.data() + g.word0;
    return std::all_of(o, o + g.nwords(), [](u64 w) { return w == 0; });
  };
  if (cfg_.reinit == "global") {
    if (std::all_of(grids_.begin(), grids_.end(), empty)) init_from_not_visible();
    return;
  }
  for (std::size_t i = 0; i < grids_.size(); ++i) {
    const LaneGrid& g = grids_[i];
    if (!empty(g)) continue;
    for (std::size_t w = g.word0; w < g.word0 + g.nwords(); ++w) occluded_[w] = valid_[w] & ~visible_[w];
    if (!disc_) continue;
    for (std::size_t c = 0; c < g.cells(); ++c) reach_[g.cell0 + c] = 0.0f;
    std::fill(kind_.begin() + static_cast<std::ptrdiff_t>(row0_[i]),
              kind_.begin() + static_cast<std::ptrdiff_t>(row0_[i] + g.rows),
              static_cast<std::uint8_t>(kernels::RowKind::mixed));  // stale: reclassified by the finish
    reach_finish(i);
  }
}

// Step 3, update: hidden road users move at most the lane's speed along s,
// into connected lanes and across at the lateral speed (docs/occlusion-tracking.md).
void GridOcclusion::propagate(double dt_s) {
  const bool par = parallel();
  // Phase 1: dilate each lane along s; what passes an end goes to overflow.
  for_lanes(threads_->arena, grids_.size(), par, [&](std::size_t i) {
    const LaneGrid& g = grids_[i];
    // Fronts move by ceil of the travelled distance in rows, carrying the
    // (non-positive) remainder: never behind the continuous front, never more
    // than one row ahead, and no drift over any number of steps.
    const double travel = remainder_[i] + g.speed_mps * dt_s;
    // Clamped in double, before the conversion to int.
    const double kd = std::ceil(travel / g.ds_m - 1e-9);
    const int k = static_cast<int>(std::clamp(kd, 0.0, static_cast<double>(max_shift_)));
    // At the cap the lane saturates (see the constructor): no remainder to keep.
    remainder_[i] = kd > max_shift_ ? 0.0 : travel - k * g.ds_m;
    shift_rows_[i] = k;
    const u64* occ = occluded_.data() + g.word0;
    u64* out = scratch_.data() + g.word0;
    kernels::dilate_forward(occ, g.rows, g.words, k, out, overflow_fwd_.data() + overflow0_[i]);
    if (g.both_ways) {
      u64* tmp = effective_.data() + g.word0;
      kernels::dilate_backward(occ, g.rows, g.words, k, tmp, overflow_bwd_.data() + overflow0_[i]);
      for (std::size_t w = 0; w < g.nwords(); ++w) out[w] |= tmp[w];
    }
  });
  // Phase 2: each lane takes in what its neighbours pushed over their ends.
  for_lanes(threads_->arena, grids_.size(), par, [&](std::size_t i) { take_in_overflow(i); });
  // Phase 3: lateral spread, then what is seen now is not occluded.
  // At most max_columns: a wider spread fills every row anyway.
  const int k_lat = cfg_.lateral_speed_mps > 0
                        ? static_cast<int>(std::min(std::ceil(cfg_.lateral_speed_mps * dt_s / cfg_.resolution_m),
                                                    static_cast<double>(cfg_.max_columns)))
                        : 0;
  for_lanes(threads_->arena, grids_.size(), par, [&](std::size_t i) {
    const LaneGrid& g = grids_[i];
    u64* out = scratch_.data() + g.word0;
    kernels::spread_lateral(out, g.rows, g.words, g.cols, k_lat);
    u64* occ = occluded_.data() + g.word0;
    for (std::size_t w = 0; w < g.nwords(); ++w) occ[w] = out[w];
    kernels::and_not_and(occ, visible_.data() + g.word0, valid_.data() + g.word0, g.nwords());
  });
}

// Propagation phase 2, one receiving lane: for each incoming link, overflow
// row o of the sending lane enters row o from the joint; each set column
// sets the receiving columns of its link mask.
void GridOcclusion::take_in_overflow(std::size_t i) {
  const LaneGrid& t = grids_[i];
  u64* out = scratch_.data() + t.word0;
  for (std::size_t li = links_in_begin_[i]; li < links_in_begin_[i + 1]; ++li) {
    const Link& k = links_[li];
    const LaneGrid& f = grids_[static_cast<std::size_t>(k.from)];
    const u64* ov = (k.backward ? overflow_bwd_ : overflow_fwd_).data() + overflow0_[static_cast<std::size_t>(k.from)];
    const int depth = std::min(shift_rows_[static_cast<std::size_t>(k.from)], t.rows);
    for (int o = 0; o < depth; ++o) {
      const u64* src = ov + static_cast<std::size_t>(o) * f.words;
      const int tr = k.backward ? t.rows - 1 - o : o;
      u64* dst = out + static_cast<std::size_t>(tr) * t.words;
      for (int w = 0; w < f.words; ++w) {
        u64 x = src[w];
        while (x) {
          const int j = w * 64 + std::countr_zero(x);
          x &= x - 1;
          const u64* m = link_masks_.data() + k.mask0 + static_cast<std::size_t>(j) * t.words;
          for (int tw = 0; tw < t.words; ++tw) dst[tw] |= m[tw];
        }
      }
    }
  }
}

}  // namespace umbra

namespace umbra {

// min_area_m2: connected occluded pieces (4-neighbours within a lanelet,
// column pairs through joins; overlaps do not join pieces) of at most that
// area are dropped. A flood fill per piece over a queue sized once: O(cells
// + join pairs * cells on exit rows).
void GridOcclusion::drop_small_pieces() {
  std::fill(piece_seen_.begin(), piece_seen_.end(), 0);
  for (std::size_t i = 0; i < grids_.size(); ++i) {
    const LaneGrid& g = grids_[i];
    for (int r = 0; r < g.rows; ++r)
      for (int c = 0; c < g.cols; ++c) {
        std::size_t end = 0;  // each piece fills the queue from its start
        push_if_occluded(i, r, c, end);
        if (end == 0) continue;
        if (flood_piece(0, end) > cfg_.min_area_m2) continue;
        for (std::size_t q = 0; q < end; ++q) {
          const std::size_t cell = piece_queue_[q];
          const CellRef at = cell_ref(cell);
          const LaneGrid& h = grids_[at.lane];
          occluded_[h.word0 + static_cast<std::size_t>(at.r) * h.words + at.c / 64] &= ~(u64{1} << (at.c % 64));
          if (!disc_) continue;
          std::uint8_t& kind = kind_[row0_[at.lane] + static_cast<std::size_t>(at.r)];
          if (full_stale_ && kind == static_cast<std::uint8_t>(kernels::RowKind::full))  // its true budgets first
            kernels::reach_fill_row(reach_.data() + h.cell0 + static_cast<std::size_t>(at.r) * h.cols, h.cols, 0.0f);
          reach_[cell] = kernels::kNoReach;
          kind = static_cast<std::uint8_t>(kernels::RowKind::mixed);
        }
      }
  }
}

// A flat cell index as its lane, row and column (the lane by its first cell).
GridOcclusion::CellRef GridOcclusion::cell_ref(std::size_t cell) const {
  const auto it = std::upper_bound(grids_.begin(), grids_.end(), cell,
                                   [](std::size_t v, const LaneGrid& x) { return v < x.cell0; });
  const std::size_t lane = static_cast<std::size_t>(it - grids_.begin() - 1);
  const LaneGrid& g = grids_[lane];
  return {lane, static_cast<int>((cell - g.cell0) / g.cols), static_cast<int>((cell - g.cell0) % g.cols)};
}

// Adds cell (r, c) of lane i to the piece when it is occluded and new.
void GridOcclusion::push_if_occluded(std::size_t i, int r, int c, std::size_t& end) {
  const LaneGrid& g = grids_[i];
  if (r < 0 || r >= g.rows || c < 0 || c >= g.cols) return;
  const std::size_t cell = g.cell0 + static_cast<std::size_t>(r) * g.cols + c;
  if (piece_seen_[cell] || !occluded(g, r, c)) return;
  piece_seen_[cell] = 1;
  piece_queue_[end++] = static_cast<std::uint32_t>(cell);
}

// Breadth-first over the piece that starts at queue[head]; returns its area.
double GridOcclusion::flood_piece(std::size_t head, std::size_t& end) {
  double area = 0;
  for (; head < end; ++head) {
    const std::size_t cell = piece_queue_[head];
    const auto [i, r, c] = cell_ref(cell);
    const LaneGrid& g = grids_[i];
    area += weight_[cell];
    push_if_occluded(i, r - 1, c, end);
    push_if_occluded(i, r + 1, c, end);
    push_if_occluded(i, r, c - 1, end);
    push_if_occluded(i, r, c + 1, end);
    // Through joins: out of this lane's exit rows, and back into senders.
    for (std::size_t k = links_out_begin_[i]; k < links_out_begin_[i + 1]; ++k) {
      const Link& l = links_[links_out_[k]];
      if (r != (l.backward ? 0 : g.rows - 1)) continue;
      const LaneGrid& t = grids_[static_cast<std::size_t>(l.to)];
      for (std::size_t p = pair_begin_[links_out_[k]]; p < pair_begin_[links_out_[k] + 1]; ++p)
        if (pair_from_[p] == c)
          push_if_occluded(static_cast<std::size_t>(l.to), l.backward ? t.rows - 1 : 0, pair_to_[p], end);
    }
    for (std::size_t li = links_in_begin_[i]; li < links_in_begin_[i + 1]; ++li) {
      const Link& l = links_[li];
      if (r != (l.backward ? g.rows - 1 : 0)) continue;
      const LaneGrid& f = grids_[static_cast<std::size_t>(l.from)];
      for (std::size_t p = pair_begin_[li]; p < pair_begin_[li + 1]; ++p)
        if (pair_to_[p] == c)
          push_if_occluded(static_cast<std::size_t>(l.from), l.backward ? 0 : f.rows - 1, pair_from_[p], end);
    }
  }
  return area;
}

}  // namespace umbra
