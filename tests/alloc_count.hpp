// The test binary's counting allocator (defined in tests/test_grid_occlusion.cpp:
// operator new, and malloc/calloc/realloc outside the sanitizer builds) and
// the zero-allocation check of a grid step that several test files share.
#pragma once

#include <atomic>

#include "umbra/config.hpp"

extern std::atomic<long> g_allocations;

namespace umbra::test {

// Steps a grid engine with `cfg` on an evaluation scenario, with 1 and 2
// threads, the ego moving and turning, point_visible() queried each step;
// expects no allocation after five warm-up steps.
void expect_grid_steps_allocate_nothing(const EngineConfig& cfg);

}  // namespace umbra::test
