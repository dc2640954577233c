// Internal to the grid model: its per-lane parallel loop and worker arena.
#pragma once

#include <cstddef>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "tsan_sync.hpp"
#include "umbra/grid_occlusion.hpp"

namespace umbra {

// Runs f(i) for every lane i: on the calling thread, or on the arena's
// threads when `parallel` (each f(i) writes only lane i's ranges).
template <class F>
void for_lanes(tbb::task_arena& arena, std::size_t n, bool parallel, F&& f) {
  if (!parallel) {
    for (std::size_t i = 0; i < n; ++i) f(i);
    return;
  }
  TsanLoop loop;
  loop.fork();
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n), [&](const tbb::blocked_range<std::size_t>& r) {
      TsanLoop::Task task(loop);
      for (std::size_t i = r.begin(); i != r.end(); ++i) f(i);
    });
  });
  loop.join();
}

struct GridOcclusion::Threads {
  tbb::task_arena arena;
  explicit Threads(int n) : arena(n > 0 ? n : tbb::task_arena::automatic) {}
};

// The construction's per-lane loop: f(i) for every lane i on the calling
// thread's arena (TBB's default: every core), as the grid's construction
// has always run (each f(i) writes only lane i's ranges). Not on the
// steps' arena: under TSan, its workers' reads of TBB's objects on the
// caller's stack (synchronised inside the uninstrumented libtbb) showed as
// races with the steps' later use of that stack.
template <class F>
void for_lanes_building(std::size_t n, F&& f) {
  TsanLoop loop;
  loop.fork();
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t i) {
    TsanLoop::Task task(loop);
    f(i);
  });
  loop.join();
}

}  // namespace umbra
