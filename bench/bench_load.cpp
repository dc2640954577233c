// Loading a scenario, stage by stage, on the paper's T-junction and one
// evaluation scenario: the CommonRoad reader (XML to Scenario), the lane
// frames alone, the road network (lane frames, links, spatial index), the
// grid engine's construction (cells, overlaps, reach stencils, depth
// buffer), all three together as `umbra run` pays them (BM_LoadWhole), and
// the safety module's reference path (crossing paths, each cell's place
// along it). A set evaluation is load-bound when these take longer than many steps.
// The Lanelet2 maps: the reader (XML, projection, links) and the network
// and grid built on what it gives.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>

#include "umbra/commonroad.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/lane_frame.hpp"
#include "umbra/lanelet2.hpp"
#include "umbra/route.hpp"
#include "umbra/safety.hpp"

namespace {
using namespace umbra;

std::string scenario_file(int which) {
  const std::string dir = std::string(UMBRA_SHARED_DIR) + "/scenarios/OcclusionAwareMotionPlanning/";
  return which == 0 ? dir + "T-Junction-left-turn.xml"
                    : dir + "evaluation_occlusion_tracking/DEU_Wolfsburg-5_1_T-3.xml";
}

// The stages before the one measured: scenario, network, a one-thread config.
struct Loaded {
  Scenario sc;
  RoadNetwork net;
  EngineConfig cfg;
  explicit Loaded(const std::string& f) : sc(read_commonroad_file(f)), net(sc) { cfg.threads = 1; }
};

bool have(benchmark::State& st, const std::string& f) {
  if (std::filesystem::exists(f)) return true;
  st.SkipWithError("shared scenarios not found");
  return false;
}

void BM_LoadRead(benchmark::State& st) {
  const std::string f = scenario_file(static_cast<int>(st.range(0)));
  if (!have(st, f)) return;
  for (auto _ : st) benchmark::DoNotOptimize(read_commonroad_file(f));
}

void BM_LoadNetwork(benchmark::State& st) {
  const std::string f = scenario_file(static_cast<int>(st.range(0)));
  if (!have(st, f)) return;
  const Scenario sc = read_commonroad_file(f);
  for (auto _ : st) benchmark::DoNotOptimize(RoadNetwork(sc));
}

// The lane frames alone (the first part of BM_LoadNetwork): each lanelet's
// bounds resampled into rungs.
void BM_LoadLaneFrames(benchmark::State& st) {
  const std::string f = scenario_file(static_cast<int>(st.range(0)));
  if (!have(st, f)) return;
  const Scenario sc = read_commonroad_file(f);
  for (auto _ : st)
    for (const Lanelet& l : sc.lanelets) benchmark::DoNotOptimize(LaneFrame(l.left_bound, l.right_bound));
}

void BM_LoadGrid(benchmark::State& st) {
  const std::string f = scenario_file(static_cast<int>(st.range(0)));
  if (!have(st, f)) return;
  const Loaded l(f);
  for (auto _ : st) benchmark::DoNotOptimize(GridOcclusion(l.net, l.cfg, l.sc.dt_s));
}

// The whole load of `umbra run` before its first step: read, network, grid.
void BM_LoadWhole(benchmark::State& st) {
  const std::string f = scenario_file(static_cast<int>(st.range(0)));
  if (!have(st, f)) return;
  EngineConfig cfg;
  cfg.threads = 1;
  for (auto _ : st) {
    const Scenario sc = read_commonroad_file(f);
    const RoadNetwork net(sc);
    benchmark::DoNotOptimize(GridOcclusion(net, cfg, sc.dt_s));
  }
}

void BM_LoadSafetyReference(benchmark::State& st) {
  const std::string f = scenario_file(static_cast<int>(st.range(0)));
  if (!have(st, f)) return;
  const Loaded l(f);
  const GridOcclusion eng(l.net, l.cfg, l.sc.dt_s);
  const Route route = plan_route(l.net, l.sc.planning_problems.at(0), f);
  for (auto _ : st) {
    SafetyModule safety(eng, l.cfg.safety, l.sc.dt_s, l.sc.obstacles.size());
    safety.set_reference(route.reference, route.lanes);
    benchmark::ClobberMemory();
  }
}

std::string map_file(int which) {
  const std::string dir = std::string(UMBRA_SHARED_DIR) + "/maps/lanelet2/";
  return dir + (which == 0 ? "mapping_example.osm" : "autoware_test_map.osm");
}

void BM_LoadLanelet2Read(benchmark::State& st) {
  const std::string f = map_file(static_cast<int>(st.range(0)));
  if (!have(st, f)) return;
  for (auto _ : st) benchmark::DoNotOptimize(read_lanelet2_file(f));
}

void BM_LoadLanelet2Network(benchmark::State& st) {
  const std::string f = map_file(static_cast<int>(st.range(0)));
  if (!have(st, f)) return;
  const Lanelet2Map m = read_lanelet2_file(f);
  for (auto _ : st) benchmark::DoNotOptimize(RoadNetwork(m.scenario));
}

void BM_LoadLanelet2Grid(benchmark::State& st) {
  const std::string f = map_file(static_cast<int>(st.range(0)));
  if (!have(st, f)) return;
  const Lanelet2Map m = read_lanelet2_file(f);
  const RoadNetwork net(m.scenario);
  EngineConfig cfg;
  cfg.threads = 1;
  for (auto _ : st) benchmark::DoNotOptimize(GridOcclusion(net, cfg, m.scenario.dt_s));
}

// 0: the paper's T-junction; 1: DEU_Wolfsburg-5_1_T-3 (the largest evaluation scenario).
BENCHMARK(BM_LoadRead)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LoadLaneFrames)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LoadNetwork)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LoadGrid)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LoadWhole)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LoadSafetyReference)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
// 0: Lanelet2's mapping_example.osm (lat/lon, projected); 1: Autoware's test map (local_x/local_y).
BENCHMARK(BM_LoadLanelet2Read)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LoadLanelet2Network)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LoadLanelet2Grid)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
