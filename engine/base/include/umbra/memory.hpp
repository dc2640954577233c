// Process-wide allocator settings for programs that load one scenario after
// another (umbra evaluate, the benchmarks, umbra.sweep's worker processes).
// The C++ library does not change them by itself: a program that embeds
// umbra chooses.
#pragma once

#include <cstddef>

namespace umbra {

// Memory freed by one scenario's load stays in the process and is reused by
// the next, instead of being handed back to the kernel and faulted in again
// (on glibc: M_TRIM_THRESHOLD raised to kRetainedFreeBytes, M_MMAP_THRESHOLD
// to kLargestHeapBlockBytes, so blocks up to that size come from the heap).
// Effect (docs/benchmarks.md, "Loading under 20 ms"): on the test machine
// fresh pages were a fifth of the T-junction's load; the process keeps up
// to kRetainedFreeBytes free beyond what it uses. No effect on results, and
// none on other C libraries (returns false there).
inline constexpr std::size_t kRetainedFreeBytes = std::size_t{256} << 20;
inline constexpr std::size_t kLargestHeapBlockBytes = std::size_t{32} << 20;
bool retain_freed_memory();

}  // namespace umbra
