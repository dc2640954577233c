// Fuzzes the Lanelet2 reader and what a map feeds next: the road network,
// a coarse grid engine with the map's occluder segments, and two steps.
// Input that cannot be used must end in InputError; anything else (another
// exception, a crash, a sanitizer report, a hang) is a bug.
#include <cstdint>
#include <string_view>

#include "umbra/error.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/lanelet2.hpp"
#include "umbra/replay.hpp"
#include "umbra/road_network.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace umbra;
  ReaderLimits lim;
  lim.max_file_bytes = 1 << 20;  // libFuzzer's inputs are far smaller
  // The first byte picks the projection, so all three paths are fuzzed.
  Lanelet2Options opt;
  if (size > 0) {
    opt.projection = static_cast<Lanelet2Options::Projection>(data[0] % 3);
    ++data, --size;
  }
  try {
    Lanelet2Map m =
        read_lanelet2_string(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.osm", opt, lim);
    RoadNetwork net(m.scenario);
    // Coarse and with a small budget, so that a huge lanelet in the input
    // meets the budget check rather than slow the fuzzer down.
    EngineConfig cfg;
    cfg.resolution_m = 2.0;
    cfg.max_cells = 50'000;
    cfg.threads = 1;
    GridOcclusion eng(net, cfg, m.scenario.dt_s, m.scenario.file);
    eng.set_static_segments(m.occluder_segments);
    Replay replay(m.scenario, eng);
    const Vec2 ego = 0.5 * (net.bounds().lo + net.bounds().hi);
    for (int t = 0; t < 2; ++t) replay.step(t, EgoState{ego, 0.3, 5.0});
  } catch (const InputError&) {}
  return 0;
}
