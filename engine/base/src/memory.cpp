#include "umbra/memory.hpp"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace umbra {

bool retain_freed_memory() {
#if defined(__GLIBC__)
  // mallopt returns 1 on success; setting either turns glibc's dynamic
  // mmap threshold off, which is the point (it would hand large blocks back).
  return mallopt(M_MMAP_THRESHOLD, static_cast<int>(kLargestHeapBlockBytes)) == 1 &&
         mallopt(M_TRIM_THRESHOLD, static_cast<int>(kRetainedFreeBytes)) == 1;
#else
  return false;
#endif
}

}  // namespace umbra
