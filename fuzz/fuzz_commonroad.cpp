// Fuzzes the CommonRoad reader and what a scenario feeds next: the road
// network, routes, a coarse grid engine and two steps. Input that cannot be
// used must end in InputError; anything else (another exception, a crash, a
// sanitizer report, a hang) is a bug.
#include <cstdint>
#include <string_view>

#include "umbra/commonroad.hpp"
#include "umbra/error.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/replay.hpp"
#include "umbra/road_network.hpp"
#include "umbra/route.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace umbra;
  ReaderLimits lim;
  lim.max_file_bytes = 1 << 20;  // libFuzzer's inputs are far smaller
  try {
    Scenario sc = read_commonroad_string(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.xml", lim);
    RoadNetwork net(sc);
    for (const PlanningProblem& pp : sc.planning_problems) {
      try {
        plan_route(net, pp, sc.file);
      } catch (const InputError&) {}
    }
    // Coarse and with a small budget, so that a huge lanelet in the input
    // meets the budget check rather than slow the fuzzer down.
    EngineConfig cfg;
    cfg.resolution_m = 2.0;
    cfg.max_cells = 50'000;
    cfg.threads = 1;
    GridOcclusion eng(net, cfg, sc.dt_s, sc.file);
    Replay replay(sc, eng);
    const Vec2 ego = 0.5 * (net.bounds().lo + net.bounds().hi);
    for (int t = 0; t < 2; ++t) replay.step(t, EgoState{ego, 0.3, 5.0});
  } catch (const InputError&) {}
  return 0;
}
