// Soak: many engine steps on one scenario, cycling through its time steps
// with the ego along its route, without a reset in between (tracking state
// carries over the wrap, as a long drive would). Checks that memory stays
// flat and results stay finite and within the road:
//   - no operator new at all after the warm-up steps (counted here), and
//   - resident memory (VmRSS, /proc/self/status) at the end within 1 MiB of
//     the value after the warm-up.
// It lives in tests/ (not bench/) because it is a pass/fail check that ctest
// runs in reduced form; it prints the figures docs/reliability.md quotes.
//
//   umbra_soak SCENARIO STEPS [--threads N]
// Exit 0 when flat and finite, 1 when not, 2 for unusable input.
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <new>
#include <string>

#include "umbra/commonroad.hpp"
#include "umbra/ego_path.hpp"
#include "umbra/error.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/replay.hpp"
#include "umbra/road_network.hpp"

// Counting allocator, as in tests/test_grid_occlusion.cpp: every form of
// operator new passes here.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
static std::atomic<long> g_allocations{0};
static void* counted(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
static void* counted_aligned(std::size_t n, std::align_val_t a) {
  ++g_allocations;
  const std::size_t al = static_cast<std::size_t>(a);
  if (void* p = std::aligned_alloc(al, (n + al - 1) / al * al + (n ? 0 : al))) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t n) { return counted(n); }
void* operator new[](std::size_t n) { return counted(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  ++g_allocations;
  return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  ++g_allocations;
  return std::malloc(n ? n : 1);
}
void* operator new(std::size_t n, std::align_val_t a) { return counted_aligned(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) { return counted_aligned(n, a); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace {

// Resident set size in KiB (VmRSS of /proc/self/status), -1 if unknown.
long rss_kib() {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (!f) return -1;
  char line[256];
  long kib = -1;
  while (std::fgets(line, sizeof line, f))
    if (std::sscanf(line, "VmRSS: %ld kB", &kib) == 1) break;
  std::fclose(f);
  return kib;
}

// Warm-up: the first steps may allocate (TBB's first tasks, lazy statics).
constexpr long kWarmupSteps = 200;
// RSS may move by a page or two (the stack, stdio); more is growth.
constexpr long kRssSlackKib = 1024;

}  // namespace

int main(int argc, char** argv) {
  using namespace umbra;
  if (argc < 3) {
    std::fprintf(stderr, "usage: umbra_soak SCENARIO STEPS [--threads N]\n");
    return 2;
  }
  const std::string file = argv[1];
  const long steps = std::atol(argv[2]);
  EngineConfig cfg;
  if (argc >= 5 && std::string(argv[3]) == "--threads") cfg.threads = std::atoi(argv[4]);
  if (steps <= kWarmupSteps) {
    std::fprintf(stderr, "error: STEPS must be more than %ld\n", kWarmupSteps);
    return 2;
  }
  if (!std::ifstream(file)) {
    std::printf("%s: %s not found (the shared scenarios)\n", UMBRA_SHARED_REQUIRED ? "error" : "skipped", file.c_str());
    return UMBRA_SHARED_REQUIRED ? 1 : 77;  // 77: ctest's SKIP_RETURN_CODE
  }
  try {
    Scenario sc = read_commonroad_file(file);
    RoadNetwork net(sc);
    GridOcclusion eng(net, cfg, sc.dt_s, file);
    Replay replay(sc, eng);
    const EgoPath ego = ego_along_route(sc, net);
    const std::size_t period = ego.states.size();
    const double road = eng.road_area_m2();
    long bad = 0, allocs_after_warmup = 0, rss_warm = -1;
    const long rss_start = rss_kib();
    long rss_max = rss_start;
    double sum_occ = 0, max_occ_all = 0;
    long moving_steps = 0;
    const auto t0 = std::chrono::steady_clock::now();
    long allocs_at_warm = 0;
    for (long k = 0; k < steps; ++k) {
      if (k == kWarmupSteps) {
        rss_warm = rss_kib();
        allocs_at_warm = g_allocations.load();
      }
      const std::size_t i = static_cast<std::size_t>(k) % period;
      const int t = ego.steps[i];
      const StepResult r = replay.step(t, ego.states[i]);
      for (double a : {r.visible_area_m2, r.occluded_area_m2, r.occluded_area_all_m2, r.memoryless_occluded_area_m2})
        if (!std::isfinite(a) || a < -1e-6 || a > road * (1 + 1e-9) + 1e-6) ++bad;
      if (r.visible_obstacles < 0 || static_cast<std::size_t>(r.visible_obstacles) > sc.obstacles.size()) ++bad;
      sum_occ += r.occluded_area_m2;
      max_occ_all = std::max(max_occ_all, r.occluded_area_all_m2);
      moving_steps += replay.occluders().segments.size() + replay.occluders().circles.size() > 0;
      if (k % 1000 == 0) rss_max = std::max(rss_max, rss_kib());
    }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    allocs_after_warmup = g_allocations.load() - allocs_at_warm;
    const long rss_end = rss_kib();
    rss_max = std::max(rss_max, rss_end);
    int dynamic = 0;
    for (const Obstacle& o : sc.obstacles) dynamic += o.role == ObstacleRole::Dynamic;
    std::printf(
        "soak %s: %ld steps (%zu-step cycle, %d dynamic obstacles, occluders in %ld steps) in %.1f s (%.0f us/step)\n"
        "  RSS KiB: start %ld, after %ld warm-up steps %ld, end %ld, max %ld\n"
        "  allocations after warm-up: %ld; out-of-range or non-finite results: %ld\n"
        "  mean occluded area in range %.1f m2, max on the road %.1f of %.1f m2\n",
        file.c_str(), steps, period, dynamic, moving_steps, secs, 1e6 * secs / static_cast<double>(steps), rss_start,
        kWarmupSteps, rss_warm, rss_end, rss_max, allocs_after_warmup, bad, sum_occ / static_cast<double>(steps),
        max_occ_all, road);
    const bool flat = allocs_after_warmup == 0 && (rss_warm < 0 || rss_end - rss_warm <= kRssSlackKib);
    if (!flat) std::printf("FAIL: memory grew\n");
    if (bad) std::printf("FAIL: %ld bad results\n", bad);
    return flat && bad == 0 ? 0 : 1;
  } catch (const InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
}
