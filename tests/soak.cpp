// Soak: long runs without a reset in between, checking that memory stays
// flat and results stay sane. Two kinds:
//   - engine: many engine steps on one scenario, cycling through its time
//     steps with the ego along its route (tracking state carries over the
//     wrap, as a long drive would);
//   - drive: the closed loop (engine step, safety update, forecasts, 800
//     planner candidates, risk check, selection, following) for CYCLES
//     planning cycles on a road the soak writes itself, long enough for the
//     ego to drive CYCLES steps, with oncoming cars, walking pedestrians and
//     parked cars that hide the sidewalk (phantoms every cycle).
// Both check:
//   - no allocation at all after the warm-up (operator new, and malloc,
//     calloc and realloc outside the sanitizer builds: tests/alloc_count.cpp),
//   - resident memory (VmRSS, /proc/self/status) at the end within 1 MiB of
//     the value after the warm-up (the drive: plus its step log, reserved
//     before the first cycle and written one record per cycle).
// It lives in tests/ (not bench/) because it is a pass/fail check that ctest
// runs in reduced form; it prints the figures docs/reliability.md quotes.
//
//   umbra_soak SCENARIO STEPS [--threads N]
//   umbra_soak --drive CYCLES [--threads N]
// Exit 0 when flat and sane, 1 when not, 2 for unusable input.
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <new>
#include <string>

#include <fcntl.h>
#include <unistd.h>

#include "alloc_count.hpp"
#include "umbra/closed_loop.hpp"
#include "umbra/commonroad.hpp"
#include "umbra/ego_path.hpp"
#include "umbra/error.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/replay.hpp"
#include "umbra/road_network.hpp"

namespace {

// Resident set size in KiB (VmRSS of /proc/self/status), -1 if unknown.
// Plain read(2) into a stack buffer: stdio's FILE would allocate, and this
// runs inside the counted region.
long rss_kib() {
  const int fd = ::open("/proc/self/status", O_RDONLY);
  if (fd < 0) return -1;
  char buf[4096];
  const ssize_t n = ::read(fd, buf, sizeof buf - 1);
  ::close(fd);
  if (n <= 0) return -1;
  buf[n] = 0;
  const char* line = std::strstr(buf, "VmRSS:");
  long kib = -1;
  if (line) std::sscanf(line, "VmRSS: %ld kB", &kib);
  return kib;
}

// Warm-up: the first steps may allocate (TBB's first tasks, lazy statics).
constexpr long kWarmupSteps = 200;
// RSS may move by a page or two (the stack, stdio); more is growth. Under
// the sanitizers their runtimes grow resident memory with no allocation of
// ours (ASan's shadow of first-touched pages and fake stack frames, TSan's
// per-thread state: the ASan drive soak grew 1.5 MiB in 900 cycles with 0
// allocations), so the bound is wider there; the allocation count, which
// stays exact, is what fails a leak.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr long kRssSlackKib = 64 * 1024;
#else
constexpr long kRssSlackKib = 1024;
#endif

// The engine soak: STEPS engine steps on one scenario (see the top).
int soak_engine(const std::string& file, long steps, int threads) {
  using namespace umbra;
  EngineConfig cfg;
  if (threads > 0) cfg.threads = threads;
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

// The drive soak's road (written here, not a shared file: no recorded
// scenario is long enough for 10,000 cycles): straight along x in lanelets of
// kSoakLaneletM, an eastbound lane (the ego's), a westbound lane beside it
// and a sidewalk on the right; parked cars on the sidewalk's road edge hide
// it (pedestrian phantoms), oncoming cars pass at kSoakOncomingMps and
// pedestrians walk the sidewalk. The goal lies at the far end, its time
// window just after the last cycle, its speed interval around
// kSoakSpeedMps, so the ego drives the whole road at about that speed.
constexpr double kSoakSpeedMps = 2.5, kSoakLaneletM = 100, kSoakLaneM = 3.5, kSoakSidewalkM = 3.0;
constexpr double kSoakRoadMarginM = 300, kSoakStartXM = 5, kSoakGoalAheadM = 10;
constexpr double kSoakOncomingMps = 8, kSoakOncomingAheadM = 150, kSoakOncomingPastM = 100;
constexpr int kSoakOncomingEvery = 150;  // steps between oncoming cars
constexpr double kSoakWalkMps = 1.2, kSoakWalkAheadM = 60;
constexpr int kSoakWalkEvery = 400, kSoakWalkSteps = 400;  // steps between pedestrians, steps each walks
constexpr double kSoakParkedEveryM = 35;

std::string xml_point(double x, double y) {
  char b[96];
  std::snprintf(b, sizeof b, "<point><x>%.3f</x><y>%.3f</y></point>", x, y);
  return b;
}

std::string soak_lanelet(int id, double x_from, double x_to, double y_left, double y_right, int pred, int succ,
                         int adj_left, const char* type) {
  std::string x = "<lanelet id=\"" + std::to_string(id) + "\"><leftBound>" + xml_point(x_from, y_left) +
                  xml_point(x_to, y_left) + "</leftBound><rightBound>" + xml_point(x_from, y_right) +
                  xml_point(x_to, y_right) + "</rightBound>";
  if (pred) x += "<predecessor ref=\"" + std::to_string(pred) + "\"/>";
  if (succ) x += "<successor ref=\"" + std::to_string(succ) + "\"/>";
  if (adj_left) x += "<adjacentLeft ref=\"" + std::to_string(adj_left) + "\" drivingDir=\"opposite\"/>";
  return x + "<laneletType>" + type + "</laneletType></lanelet>\n";
}

// One moving obstacle from step t0 for `steps` steps along x at vx (m/s).
std::string soak_mover(int id, const char* type, double length, double width, double x0, double y, double vx, int t0,
                       int steps, double dt) {
  const double heading = vx < 0 ? 3.14159265358979 : 0.0;
  auto state = [&](int k, bool initial) {
    char b[256];
    std::snprintf(b, sizeof b,
                  "<%s><position>%s</position><orientation><exact>%.5f</exact></orientation><time><exact>%d</exact>"
                  "</time><velocity><exact>%.3f</exact></velocity></%s>",
                  initial ? "initialState" : "state", xml_point(x0 + vx * k * dt, y).c_str(), heading, t0 + k,
                  std::abs(vx), initial ? "initialState" : "state");
    return std::string(b);
  };
  std::string x = "<dynamicObstacle id=\"" + std::to_string(id) + "\"><type>" + type +
                  "</type><shape><rectangle><length>" + std::to_string(length) + "</length><width>" +
                  std::to_string(width) + "</width></rectangle></shape>" + state(0, true) + "<trajectory>";
  for (int k = 1; k < steps; ++k) x += state(k, false);
  return x + "</trajectory></dynamicObstacle>\n";
}

std::string soak_road_xml(long cycles, double dt) {
  const double drive_m = static_cast<double>(cycles) * dt * kSoakSpeedMps;
  const int n = static_cast<int>(std::ceil((drive_m + kSoakRoadMarginM) / kSoakLaneletM));
  const double road_end = n * kSoakLaneletM;
  std::string x = "<?xml version=\"1.0\"?>\n<commonRoad timeStepSize=\"" + std::to_string(dt) +
                  "\" commonRoadVersion=\"2020a\" benchmarkID=\"UMBRA_soak_road\">\n";
  for (int i = 0; i < n; ++i) {
    const double a = i * kSoakLaneletM, b = a + kSoakLaneletM;
    x += soak_lanelet(1000 + i, a, b, kSoakLaneM, 0, i ? 1000 + i - 1 : 0, i + 1 < n ? 1000 + i + 1 : 0, 2000 + i,
                      "urban");
    x += soak_lanelet(2000 + i, b, a, kSoakLaneM, 2 * kSoakLaneM, i + 1 < n ? 2000 + i + 1 : 0, i ? 2000 + i - 1 : 0,
                      1000 + i, "urban");
    x += soak_lanelet(3000 + i, a, b, 0, -kSoakSidewalkM, i ? 3000 + i - 1 : 0, i + 1 < n ? 3000 + i + 1 : 0, 0,
                      "sidewalk");
  }
  int id = 1;
  for (double px = kSoakParkedEveryM; px < road_end; px += kSoakParkedEveryM)
    x += "<staticObstacle id=\"" + std::to_string(id++) +
         "\"><type>parkedVehicle</type><shape><rectangle><length>4.5</length><width>1.8</width></rectangle>"
         "</shape><initialState><position>" +
         xml_point(px, -0.9) +
         "</position><orientation><exact>0</exact></orientation><time><exact>0</exact></time></initialState>"
         "</staticObstacle>\n";
  auto ego_x = [&](int t) { return kSoakStartXM + kSoakSpeedMps * t * dt; };
  const int pass_steps =
      static_cast<int>((kSoakOncomingAheadM + kSoakOncomingPastM) / ((kSoakOncomingMps + kSoakSpeedMps) * dt));
  for (int t = 0; t < cycles; t += kSoakOncomingEvery)
    x += soak_mover(id++, "car", 4.5, 1.8, ego_x(t) + kSoakOncomingAheadM, 1.5 * kSoakLaneM, -kSoakOncomingMps, t,
                    pass_steps, dt);
  for (int t = 0; t < cycles; t += kSoakWalkEvery)
    x += soak_mover(id++, "pedestrian", 0.5, 0.5, ego_x(t) + kSoakWalkAheadM, -0.75 * kSoakSidewalkM, kSoakWalkMps, t,
                    kSoakWalkSteps, dt);
  char pp[1024];
  std::snprintf(pp, sizeof pp,
                "<planningProblem id=\"%d\"><initialState><position>%s</position><orientation><exact>0</exact>"
                "</orientation><time><exact>0</exact></time><velocity><exact>%.3f</exact></velocity><yawRate><exact>0"
                "</exact></yawRate><slipAngle><exact>0</exact></slipAngle></initialState><goalState><position>"
                "<rectangle><length>20</length><width>3</width><orientation>0</orientation><center><x>%.3f</x><y>%.3f</"
                "y></center>"
                "</rectangle></position><time><intervalStart>%ld</intervalStart><intervalEnd>%ld</intervalEnd></time>"
                "<velocity><intervalStart>%.3f</intervalStart><intervalEnd>%.3f</intervalEnd></velocity></goalState>"
                "</planningProblem>\n",
                id, xml_point(kSoakStartXM, 0.5 * kSoakLaneM).c_str(), kSoakSpeedMps,
                kSoakStartXM + drive_m + kSoakGoalAheadM, 0.5 * kSoakLaneM, cycles + 1,
                cycles + static_cast<long>(kSoakRoadMarginM / (kSoakSpeedMps * dt)), kSoakSpeedMps - 1,
                kSoakSpeedMps + 1);
  return x + pp + "</commonRoad>\n";
}

// Warm-up of the drive soak: the first cycles may allocate (TBB's first
// tasks, lazy statics, the first forecasts' branches).
constexpr long kWarmupCycles = 100;

// The drive soak: CYCLES planning cycles on soak_road_xml (see the top).
int soak_drive(long cycles, int threads) {
  using namespace umbra;
  if (cycles <= kWarmupCycles) {
    std::fprintf(stderr, "error: CYCLES must be more than %ld\n", kWarmupCycles);
    return 2;
  }
  const Scenario sc = read_commonroad_string(soak_road_xml(cycles, 0.1), "soak_road.xml");
  DriveOptions o;
  o.steps = static_cast<int>(cycles);
  if (threads > 0) o.cfg.threads = threads;
  long cycle = 0, allocs_at_warm = 0, rss_warm = -1, rss_max = -1, first_alloc_cycle = -1, allocs_then = 0;
  double sum_us = 0, max_us = 0, sum_phantoms = 0;
  const long rss_start = rss_kib();
  const auto t0 = std::chrono::steady_clock::now();
  const DriveResult r = drive(sc, o, [&](const DriveView& v) {
    ++cycle;
    const long now = g_allocations.load();
    if (cycle == kWarmupCycles) {
      allocs_at_warm = now;
      rss_warm = rss_max = rss_kib();
    } else if (cycle > kWarmupCycles) {
      if (first_alloc_cycle < 0 && now != allocs_then) first_alloc_cycle = cycle;
      if (cycle % 1000 == 0) rss_max = std::max(rss_max, rss_kib());
      sum_us += v.step.step_us;
      max_us = std::max(max_us, v.step.step_us);
      sum_phantoms += static_cast<double>(v.step.phantoms);
    }
    allocs_then = now;
  });
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const long allocs = cycle > kWarmupCycles ? allocs_then - allocs_at_warm : -1;  // to the last cycle's end
  const long rss_end = rss_kib();
  rss_max = std::max(rss_max, rss_end);
  const long counted = cycle - kWarmupCycles;
  const long log_kib = static_cast<long>(r.steps.capacity() * sizeof(DriveStep) / 1024);
  std::printf(
      "soak drive: %ld of %ld cycles (%zu obstacles, %.1f phantoms per cycle) in %.1f s; cycle mean %.0f us, max %.0f "
      "us\n  RSS KiB: start %ld, after %ld warm-up cycles %ld, end %ld, max %ld (step log %ld KiB)\n"
      "  allocations after warm-up: %ld (first in cycle %ld); collision: %s; the ego drove %.0f m\n",
      cycle, cycles, sc.obstacles.size(), sum_phantoms / static_cast<double>(std::max(counted, 1L)), secs,
      sum_us / static_cast<double>(std::max(counted, 1L)), max_us, rss_start, kWarmupCycles, rss_warm, rss_end, rss_max,
      log_kib, allocs, first_alloc_cycle, r.collision ? "yes" : "no",
      r.steps.empty() ? 0.0 : r.steps.back().x - kSoakStartXM);
  const bool flat = allocs == 0 && (rss_warm < 0 || rss_end - rss_warm <= kRssSlackKib + log_kib);
  if (!flat) std::printf("FAIL: memory grew\n");
  if (cycle != cycles || r.collision) std::printf("FAIL: the drive ended early or collided\n");
  return flat && cycle == cycles && !r.collision ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  const bool drive_mode = argc >= 3 && std::string(argv[1]) == "--drive";
  if (argc < 3 || (argc != 3 && argc != 5) || (argc == 5 && std::string(argv[3]) != "--threads")) {
    std::fprintf(stderr,
                 "usage: umbra_soak SCENARIO STEPS [--threads N]\n       umbra_soak --drive CYCLES [--threads N]\n");
    return 2;
  }
  const long count = std::atol(argv[2]);
  const int threads = argc == 5 ? std::atoi(argv[4]) : 0;
  try {
    return drive_mode ? soak_drive(count, threads) : soak_engine(argv[1], count, threads);
  } catch (const umbra::InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
}
