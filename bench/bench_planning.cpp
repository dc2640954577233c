// The planning cycle of the closed loop on one core: the engine step, the
// 800 Frenet candidates (kinematics, road, cost, hard collisions), the
// safety module's assessment of every feasible one and the selection. Each
// iteration drives kSteps cycles of a scenario (mode ours, paper profile,
// one thread) and reports the cycles' p50, p99 and max, the mean candidate,
// feasible and phantom counts.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "umbra/closed_loop.hpp"
#include "umbra/commonroad.hpp"

namespace {
using namespace umbra;

constexpr int kSteps = 60;  // 6 s: the T-junction's approach and turn

std::string planning_file(int which) {
  const std::string dir = std::string(UMBRA_SHARED_DIR) + "/scenarios/";
  switch (which) {
    case 0: return dir + "OcclusionAwareMotionPlanning/T-Junction-left-turn.xml";
    case 1: return dir + "OcclusionAwareMotionPlanning/evaluation_occlusion_tracking/DEU_Wolfsburg-5_1_T-3.xml";
    case 2: return dir + "Frenetix-Motion-Planner/ZAM_Tjunction-1_23_T-1.xml";
    case 3: return dir + "extra/USA_Lanker-1_1_T-1.xml";
    default: return dir + "extra/DEU_Ffb-1_366_P--5139.xml";
  }
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
}

void BM_PlanningCycle(benchmark::State& st) {
  const std::string f = planning_file(static_cast<int>(st.range(0)));
  if (!std::filesystem::exists(f)) {
    st.SkipWithError("shared scenarios not found");
    return;
  }
  const Scenario sc = read_commonroad_file(f);
  DriveOptions o;
  o.steps = kSteps;
  o.cfg.threads = 1;
  std::vector<double> us;
  double candidates = 0, feasible = 0, phantoms = 0, cycles = 0;
  for (auto _ : st) {
    const DriveResult r = drive(sc, o);
    for (const DriveStep& s : r.steps) {
      us.push_back(s.step_us);
      candidates += s.candidates;
      feasible += s.feasible;
      phantoms += s.phantoms;
      cycles += 1;
    }
  }
  st.counters["cycle_us_p50"] = quantile(us, 0.5);
  st.counters["cycle_us_p99"] = quantile(us, 0.99);
  st.counters["cycle_us_max"] = us.empty() ? 0 : *std::max_element(us.begin(), us.end());
  st.counters["candidates"] = cycles > 0 ? candidates / cycles : 0;
  st.counters["feasible"] = cycles > 0 ? feasible / cycles : 0;
  st.counters["phantoms"] = cycles > 0 ? phantoms / cycles : 0;
}
// 0: the paper's T-junction, 1: an evaluation scenario (Wolfsburg-5), 2: a
// Frenetix T-junction; the heaviest of the evaluation set: 3: USA_Lanker-1_1
// (24 vehicles, each along up to three lane branches, until its goal ends
// the drive), 4: DEU_Ffb-1_366_P (362 pedestrians, most of them near the ego
// in the first two cycles).
BENCHMARK(BM_PlanningCycle)->DenseRange(0, 4)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
