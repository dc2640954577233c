// Fuzzes the YAML configuration (umbra run --config FILE.yaml). A
// configuration that is accepted must also build an engine on a small network
// (or fail there with InputError, e.g. a budget) and run a step with finite
// results.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <string>

#include "umbra/commonroad.hpp"
#include "umbra/config.hpp"
#include "umbra/config_yaml.hpp"
#include "umbra/error.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/road_network.hpp"

namespace {
// Two short lanes in a row (8 m x 3 m each: 768 cells at the default 0.25 m);
// small enough that any resolution the budget allows builds quickly.
const char* kNetwork = R"(<?xml version="1.0"?>
<commonRoad timeStepSize="0.1" commonRoadVersion="2020a">
<lanelet id="1"><leftBound><point><x>0</x><y>1.5</y></point><point><x>8</x><y>1.5</y></point></leftBound>
<rightBound><point><x>0</x><y>-1.5</y></point><point><x>8</x><y>-1.5</y></point></rightBound><successor ref="2"/><laneletType>urban</laneletType></lanelet>
<lanelet id="2"><leftBound><point><x>8</x><y>1.5</y></point><point><x>16</x><y>1.5</y></point></leftBound>
<rightBound><point><x>8</x><y>-1.5</y></point><point><x>16</x><y>-1.5</y></point></rightBound><predecessor ref="1"/><laneletType>sidewalk</laneletType></lanelet>
</commonRoad>)";
// See LLVMFuzzerTestOneInput: the engine each input builds stays small.
constexpr std::size_t kMaxFuzzCells = 1'000;
constexpr double kMaxFuzzRangeM = 1000.0;
// Cells no finer than this (48 on the two lanes): construction dominates an
// input's time (under ASan and coverage, ~5 us per cell at 0.25 m), and its
// code paths do not depend on the cell count.
constexpr double kMinFuzzResolutionM = 1.0;
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace umbra;
  static const Scenario sc = read_commonroad_string(kNetwork, "net.xml");
  static const RoadNetwork net(sc);
  EngineConfig cfg;
  try {
    cfg = config_from_yaml_string(std::string(reinterpret_cast<const char*>(data), size), "fuzz.yaml");
  } catch (const InputError&) {
    return 0;
  }
  // Each accepted configuration builds an engine: keep it small, so that an
  // input takes well under a millisecond (docs/reliability.md). Finer grids
  // meet the cell budget (the check is what is exercised), and a range this
  // long already spans every angular-bin count the two lanes can need (the
  // bin budget itself is a fault test in tests/cli_faults.sh).
  cfg.max_cells = std::min<std::size_t>(cfg.max_cells, kMaxFuzzCells);
  if (cfg.resolution_m < kMinFuzzResolutionM) cfg.resolution_m = kMinFuzzResolutionM;
  cfg.sensor_range_m = std::min(cfg.sensor_range_m, kMaxFuzzRangeM);
  for (SensorMount& m : cfg.sensors) m.range_m = std::min(m.range_m, kMaxFuzzRangeM);
  cfg.threads = 1;
  try {
    GridOcclusion eng(net, cfg, sc.dt_s, "fuzz.yaml");
    Outlines occ, targets;
    for (int t = 0; t < 3; ++t) {
      StepResult r = eng.step(t, EgoState{Vec2(10, 0), 0.0, 1.0}, occ, targets);
      if (!std::isfinite(r.visible_area_m2) || !std::isfinite(r.occluded_area_m2) || r.occluded_area_m2 < 0 ||
          !std::isfinite(r.occluded_area_all_m2))
        std::abort();
    }
  } catch (const InputError&) {}
  return 0;
}
