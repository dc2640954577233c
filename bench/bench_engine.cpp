// Whole engine steps on the paper's scenarios (T-junction and the seven
// evaluation scenarios), along each planning problem's route, with 1 and 2
// threads, and the polygon variant's step (BM_PolygonStep, one thread) on
// the same replays. Reports the time per step and the engines' own
// per-step p50/p99/max. BM_EngineStepAlongS: the same steps with the along-s
// tracking model, for the ratio disc / along_s in one run.
// BM_EngineStepSensors: the same steps with 1, 2 and 4 sensors of 60 m all
// around (docs/inputs.md, "Several sensors"), for the cost per sensor.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "umbra/commonroad.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/polygon_occlusion.hpp"
#include "umbra/replay.hpp"
#include "umbra/route.hpp"

namespace {
using namespace umbra;

// A scenario, one model and its replay, the ego along the route.
struct Fixture {
  Scenario sc;
  std::unique_ptr<RoadNetwork> net;
  std::unique_ptr<GridOcclusion> eng;
  std::unique_ptr<PolygonOcclusion> poly;
  std::unique_ptr<Replay> replay;
  std::vector<EgoState> ego;
};

// n mounted sensors, each 60 m all around: 1 the default at the centre;
// 2 front and rear bumper; 4 the four corners of a car.
std::vector<SensorMount> bench_sensors(int n) {
  if (n == 2) return {{2.0, 0.0, 0.0, 60.0, 360.0}, {-2.0, 0.0, M_PI, 60.0, 360.0}};
  if (n == 4)
    return {{2.0, 0.9, 0.0, 60.0, 360.0},
            {2.0, -0.9, 0.0, 60.0, 360.0},
            {-2.0, 0.9, M_PI, 60.0, 360.0},
            {-2.0, -0.9, M_PI, 60.0, 360.0}};
  return {};
}

std::unique_ptr<Fixture> load(const std::string& file, int threads, double res, bool polygon = false,
                              const std::string& model = "disc", int sensors = 1) {
  auto r = std::make_unique<Fixture>();
  r->sc = read_commonroad_file(file);
  r->net = std::make_unique<RoadNetwork>(r->sc);
  EngineConfig cfg;
  cfg.sensors = bench_sensors(sensors);
  cfg.threads = threads;
  cfg.tracking_model = model;
  cfg.resolution_m = res;
  if (polygon) {
    r->poly = std::make_unique<PolygonOcclusion>(*r->net, cfg, r->sc.dt_s);
    r->replay = std::make_unique<Replay>(r->sc, *r->poly);
  } else {
    r->eng = std::make_unique<GridOcclusion>(*r->net, cfg, r->sc.dt_s);
    r->replay = std::make_unique<Replay>(r->sc, *r->eng);
  }
  const PlanningProblem& pp = r->sc.planning_problems.at(0);
  Route route = plan_route(*r->net, pp, file);
  auto s0 = route.reference.project(*pp.initial_state.position);
  const double v = std::max(1.0, pp.initial_state.velocity_mps->mid());
  for (int t = 0; t <= r->sc.last_step(); ++t) {
    const double s = s0->s + v * r->sc.dt_s * t;
    if (s > route.reference.length()) break;
    r->ego.push_back({route.reference.point(s), route.reference.heading(s), v});
  }
  return r;
}

void BM_EngineStep(benchmark::State& st, std::string file, int threads, double res, std::string model, int sensors) {
  if (!std::filesystem::exists(file)) {
    st.SkipWithError("shared scenario not found");
    return;
  }
  auto r = load(file, threads, res, false, model, sensors);
  std::size_t k = 0;
  std::vector<double> step_us;
  step_us.reserve(1 << 20);
  for (auto _ : st) {
    const int t = static_cast<int>(k % r->ego.size());
    if (t == 0) r->eng->reset();
    const StepResult& res_t = r->replay->step(t, r->ego[static_cast<std::size_t>(t)]);
    if (step_us.size() < step_us.capacity()) step_us.push_back(res_t.step_us);
    ++k;
  }
  st.SetItemsProcessed(st.iterations() * static_cast<long>(r->eng->cell_count()));
  st.counters["cells"] = static_cast<double>(r->eng->cell_count());
  // The engine's own per-step time (steady clock inside step()).
  std::sort(step_us.begin(), step_us.end());
  auto pct = [&](double q) {
    return step_us.empty() ? 0.0 : step_us[std::min(step_us.size() - 1, static_cast<std::size_t>(q * step_us.size()))];
  };
  st.counters["p50_us"] = pct(0.50);
  st.counters["p99_us"] = pct(0.99);
  st.counters["max_us"] = step_us.empty() ? 0.0 : step_us.back();
}

// The polygon variant on the same replay (one thread, GEOS), so one run of
// this program gives the speed ratio polygon / grid. One iteration is a whole
// lap of the scenario (a step costs milliseconds, and the first steps, with
// no history, are not typical); the counters are per step.
void BM_PolygonStep(benchmark::State& st, std::string file) {
  if (!std::filesystem::exists(file)) {
    st.SkipWithError("shared scenario not found");
    return;
  }
  auto r = load(file, 1, 0.25, true);
  std::vector<double> step_us;
  for (auto _ : st) {
    r->poly->reset();
    for (std::size_t t = 0; t < r->ego.size(); ++t) {
      step_us.push_back(r->replay->step(static_cast<int>(t), r->ego[t]).step_us);
    }
  }
  st.SetItemsProcessed(st.iterations() * static_cast<long>(r->ego.size()));
  std::sort(step_us.begin(), step_us.end());
  auto pct = [&](double q) {
    return step_us.empty() ? 0.0 : step_us[std::min(step_us.size() - 1, static_cast<std::size_t>(q * step_us.size()))];
  };
  st.counters["p50_us"] = pct(0.50);
  st.counters["p99_us"] = pct(0.99);
  st.counters["max_us"] = step_us.empty() ? 0.0 : step_us.back();
}

const int registered = [] {
  const std::string dir = std::string(UMBRA_SHARED_DIR) + "/scenarios/OcclusionAwareMotionPlanning/";
  std::vector<std::string> files = {dir + "T-Junction-left-turn.xml"};
  if (std::filesystem::exists(dir + "evaluation_occlusion_tracking"))
    for (const auto& e : std::filesystem::directory_iterator(dir + "evaluation_occlusion_tracking"))
      files.push_back(e.path().string());
  std::sort(files.begin() + 1, files.end());
  for (const std::string& f : files)
    for (int threads : {1, 2}) {
      const std::string name =
          "BM_EngineStep/" + std::filesystem::path(f).stem().string() + "/threads:" + std::to_string(threads);
      benchmark::RegisterBenchmark(name.c_str(), BM_EngineStep, f, threads, 0.25, std::string("disc"), 1)
          ->Unit(benchmark::kMicrosecond);
    }
  // The along-s tracking model on one thread: the disc model's cost as a
  // ratio within one run (docs/benchmarks.md).
  for (const std::string& f : files) {
    const std::string name = "BM_EngineStepAlongS/" + std::filesystem::path(f).stem().string() + "/threads:1";
    benchmark::RegisterBenchmark(name.c_str(), BM_EngineStep, f, 1, 0.25, std::string("along_s"), 1)
        ->Unit(benchmark::kMicrosecond);
  }
  // 1, 2 and 4 sensors on the T-junction and the first evaluation scenario,
  // one thread: the cost of a sensor as a ratio within one run.
  for (std::size_t i = 0; i < std::min<std::size_t>(2, files.size()); ++i)
    for (int n : {1, 2, 4}) {
      const std::string name = "BM_EngineStepSensors/" + std::filesystem::path(files[i]).stem().string() +
                               "/sensors:" + std::to_string(n) + "/threads:1";
      benchmark::RegisterBenchmark(name.c_str(), BM_EngineStep, files[i], 1, 0.25, std::string("disc"), n)
          ->Unit(benchmark::kMicrosecond);
    }
  for (const std::string& f : files) {
    const std::string name = "BM_PolygonStep/" + std::filesystem::path(f).stem().string();
    benchmark::RegisterBenchmark(name.c_str(), BM_PolygonStep, f)->Unit(benchmark::kMicrosecond);
  }
  return 0;
}();

}  // namespace
