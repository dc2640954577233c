// The benchmarks' main: Google Benchmark's, after the allocator setting that
// the umbra program makes too (umbra/memory.hpp), so that the loading
// benchmarks measure a load as `umbra evaluate` pays it from its second
// scenario on. UMBRA_BENCH_FRESH_MEMORY=1 leaves the allocator as it is
// (every load then faults in fresh pages, as a process's first load does).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <cstring>

#include "umbra/memory.hpp"

int main(int argc, char** argv) {
  const char* fresh = std::getenv("UMBRA_BENCH_FRESH_MEMORY");
  if (!(fresh && std::strcmp(fresh, "1") == 0)) umbra::retain_freed_memory();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
