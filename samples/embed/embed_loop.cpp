// Embedding example (docs/api.md): umbra in a fixed-rate vehicle loop with
// obstacles fed from outside. The road network comes from a CommonRoad file
// (only its lanelets and planning problem are used); the obstacles are
// synthetic boxes moving along lane centre lines, generated here each tick.
// Per tick: Engine::step (grid engine + safety update), then assess() of a
// batch of candidate trajectories. Prints latency p50/p99/max per phase and
// the worst tick, and counts heap allocations after the first tick.
//
//   embed_loop [SCENARIO] [--steps N] [--rate HZ] [--obstacles N]
//              [--trajectories N] [--threads N] [--require-no-alloc]
//
// --rate 0 (the default) runs ticks back to back; --rate 10 sleeps until
// each next 100 ms tick and counts overruns. --require-no-alloc exits 3
// when any tick after the first allocated.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <string>
#include <thread>
#include <vector>

#include "umbra/commonroad.hpp"
#include "umbra/engine.hpp"
#include "umbra/error.hpp"
#include "umbra/route.hpp"

#ifndef UMBRA_EMBED_DEFAULT_SCENARIO
#define UMBRA_EMBED_DEFAULT_SCENARIO "umbra_t_junction.xml"
#endif

// Counting allocator: shows that the loop does not allocate.
namespace {
std::atomic<long> g_allocations{0};
}
void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace {

using namespace umbra;
using Clock = std::chrono::steady_clock;

struct Options {
  std::string scenario = UMBRA_EMBED_DEFAULT_SCENARIO;
  int steps = 300;
  double rate_hz = 0;
  int obstacles = 16;
  int trajectories = 64;
  int threads = 1;
  bool require_no_alloc = false;
};

// A synthetic road user: a box on a lane centre line at arc length s.
struct Mover {
  int lane = 0;
  double s = 0, speed = 0, length = 4.5, width = 1.8;
  AgentType type = AgentType::Car;
};

// Advances along the lane; at its end onto the first successor, or back to
// the lane's start when it has none. Allocation-free.
void advance(const RoadNetwork& net, Mover& m, double dt) {
  m.s += m.speed * dt;
  for (int guard = 0; guard < 8 && m.s > net.lane(m.lane).length(); ++guard) {
    const Lane& l = net.lane(m.lane);
    m.s -= l.length();
    if (!l.successors.empty()) m.lane = l.successors.front();
  }
  m.s = std::min(m.s, net.lane(m.lane).length());
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::min(v.size() - 1, i == 0 ? 0 : i - 1)];
}

int usage() {
  std::fputs(
      "usage: embed_loop [SCENARIO] [--steps N] [--rate HZ] [--obstacles N] [--trajectories N] [--threads N] "
      "[--require-no-alloc]\n",
      stderr);
  return 1;
}

// Reads the options into `o`; false with `status` (1, after the usage line)
// for an unknown option. A missing or bad number exits with usage().
bool parse_options(int argc, char** argv, Options& o, int& status) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto num = [&](double lo) {
      if (i + 1 >= argc) std::exit(usage());
      const double v = std::atof(argv[++i]);
      if (!(v >= lo)) std::exit(usage());
      return v;
    };
    if (a == "--steps") o.steps = static_cast<int>(num(1));
    else if (a == "--rate") o.rate_hz = num(0);
    else if (a == "--obstacles") o.obstacles = static_cast<int>(num(0));
    else if (a == "--trajectories") o.trajectories = static_cast<int>(num(1));
    else if (a == "--threads") o.threads = static_cast<int>(num(0));
    else if (a == "--require-no-alloc") o.require_no_alloc = true;
    else if (!a.empty() && a[0] != '-') o.scenario = a;
    else {
      status = usage();
      return false;
    }
  }
  return true;
}

Route ego_route(const Scenario& sc, const RoadNetwork& net) {
  if (sc.planning_problems.empty()) throw InputError(sc.file, 0, "no planning problem: no ego route");
  return plan_route(net, sc.planning_problems.front(), sc.file);
}

EngineConfig engine_config(const Options& o) {
  EngineConfig cfg;
  cfg.threads = o.threads;
  cfg.safety.max_trajectories = o.trajectories;
  return cfg;
}

// Obstacles: every fourth a parked truck, the others cars at 3..7 m/s,
// spread over the non-walkable lanes.
std::vector<Mover> place_movers(const RoadNetwork& net, int count) {
  std::vector<int> roads;
  for (const Lane& l : net.lanes())
    if (!l.walkable) roads.push_back(l.index);
  std::vector<Mover> movers(static_cast<std::size_t>(count));
  for (int k = 0; k < count; ++k) {
    Mover& m = movers[static_cast<std::size_t>(k)];
    m.lane = roads[static_cast<std::size_t>(k) % roads.size()];
    m.s = std::fmod(7.3 * k + 5.0, net.lane(m.lane).length());
    if (k % 4 == 0) {
      m.type = AgentType::Truck;
      m.length = 9.0;
      m.width = 2.5;
    } else {
      m.speed = 3.0 + k % 5;
    }
  }
  return movers;
}

// Per-tick measurements, sized before the loop.
struct Stats {
  explicit Stats(int steps)
      : t_step(static_cast<std::size_t>(steps)),
        t_grid(t_step.size()),
        t_assess(t_step.size()),
        t_total(t_step.size()),
        phantoms(t_step.size()),
        visible(t_step.size()) {}
  std::vector<double> t_step, t_grid, t_assess, t_total;
  std::vector<int> phantoms, visible;
  long allocs_after_first = 0;
  int overruns = 0;
};

// Everything the loop needs, built (and allocated) before it runs: the
// road, the ego's route, the engine, the synthetic obstacles and the batch
// of candidate trajectories.
struct Loop {
  explicit Loop(const Options& o);
  // One tick at time index t: inputs, Engine::step, assess + select.
  // Allocation-free.
  void tick(int t, Stats& st);

  Options opt;
  const Scenario sc;
  const RoadNetwork net;
  const Route route;
  const double dt;
  const EngineConfig cfg;
  Engine eng;
  std::vector<Mover> movers;
  std::vector<Observation> obs;
  // Candidate trajectories: along the reference path at constant
  // accelerations from -4 to +2 m/s2, at lateral offsets -0.5, 0, 0.5 m.
  const int T;
  TrajectoryBatch batch;
  std::vector<TrajectoryRisk> risks;
  double v0 = 0, ego_s = 0;

 private:
  EgoState ego_at(double s_now) const;
  void report_obstacles(int t);
  void fill_candidates(const EgoState& ego, double s_now);
};

Loop::Loop(const Options& o)
    : opt(o),
      sc(read_commonroad_file(o.scenario)),
      net(sc),
      route(ego_route(sc, net)),
      dt(sc.dt_s),
      cfg(engine_config(o)),
      eng(net, cfg, dt, static_cast<std::size_t>(o.obstacles)),
      movers(place_movers(net, o.obstacles)),
      obs(movers.size()),
      T(eng.safety().horizon_steps()),
      risks(static_cast<std::size_t>(o.trajectories)) {
  eng.set_reference(route);
  batch.resize(o.trajectories, T);
  const auto& init = sc.planning_problems.front().initial_state;
  v0 = std::max(1.0, init.velocity_mps ? init.velocity_mps->mid() : 5.0);
  if (init.position)
    if (const auto f = route.reference.project(*init.position)) ego_s = std::max(0.0, f->s);
}

EgoState Loop::ego_at(double s_now) const {
  EgoState ego;
  ego.position = route.reference.point(s_now);
  ego.orientation_rad = route.reference.heading(s_now);
  ego.velocity_mps = s_now < route.reference.length() ? v0 : 0.0;
  return ego;
}

void Loop::report_obstacles(int t) {
  for (std::size_t k = 0; k < movers.size(); ++k) {
    Mover& m = movers[k];
    if (t > 0) advance(net, m, dt);
    const Lane& l = net.lane(m.lane);
    Observation& ob = obs[k];
    ob.slot = static_cast<int>(k);
    ob.id = static_cast<Id>(1000 + k);
    ob.type = m.type;
    ob.is_static = m.speed == 0;
    ob.position = l.frame.point(m.s, 0.0);
    ob.orientation_rad = l.frame.heading(m.s);
    ob.velocity_mps = m.speed;
    ob.length_m = m.length;
    ob.width_m = m.width;
  }
}

void Loop::fill_candidates(const EgoState& ego, double s_now) {
  for (int i = 0; i < opt.trajectories; ++i) {
    const double a =
        opt.trajectories > 1 ? -4.0 + 6.0 * static_cast<double>(i / 3) / std::max(1, (opt.trajectories - 1) / 3) : 0.0;
    const double d = 0.5 * (i % 3 - 1);
    for (int k = 0; k < T; ++k) {
      const double tk = k * dt;
      const double v = std::max(0.0, ego.velocity_mps + a * tk);
      const double tv = a < 0 ? std::min(tk, ego.velocity_mps / -a) : tk;  // stops, does not reverse
      const double s = s_now + ego.velocity_mps * tv + 0.5 * a * tv * tv;
      const std::size_t j = static_cast<std::size_t>(i) * static_cast<std::size_t>(T) + static_cast<std::size_t>(k);
      const Vec2 p = route.reference.point(s, d * std::min(1.0, tk));
      batch.x[j] = p.x();
      batch.y[j] = p.y();
      batch.orientation_rad[j] = route.reference.heading(s);
      batch.velocity_mps[j] = v;
    }
  }
}

void Loop::tick(int t, Stats& st) {
  const long alloc0 = g_allocations.load(std::memory_order_relaxed);
  const auto t0 = Clock::now();
  // 1. What the outside world reports this tick (here: made up).
  const double s_now = std::min(ego_s + v0 * dt * t, route.reference.length());
  const EgoState ego = ego_at(s_now);
  report_obstacles(t);
  fill_candidates(ego, s_now);
  // 2. umbra: visibility, occlusion tracking, phantoms; then the risk.
  const auto t1 = Clock::now();
  const StepResult& r = eng.step(t, ego, obs);
  const auto t2 = Clock::now();
  eng.assess(batch, risks);
  const Selection sel = eng.select(batch, risks);
  const auto t3 = Clock::now();
  (void)sel;

  const std::size_t k = static_cast<std::size_t>(t);
  st.t_grid[k] = r.step_us;
  st.t_step[k] = std::chrono::duration<double, std::micro>(t2 - t1).count();
  st.t_assess[k] = std::chrono::duration<double, std::micro>(t3 - t2).count();
  st.t_total[k] = std::chrono::duration<double, std::micro>(t3 - t0).count();
  st.phantoms[k] = eng.safety().phantom_count();
  st.visible[k] = r.visible_obstacles;
  if (t > 0) st.allocs_after_first += g_allocations.load(std::memory_order_relaxed) - alloc0;
}

// The ticks, back to back or at the rate: sleeps until each next tick and
// counts overruns.
void run(Loop& loop, Stats& st) {
  const Options& o = loop.opt;
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.rate_hz > 0 ? 1.0 / o.rate_hz : 0.0));
  auto next_tick = Clock::now();
  for (int t = 0; t < o.steps; ++t) {
    loop.tick(t, st);
    if (o.rate_hz > 0) {
      next_tick += period;
      if (Clock::now() > next_tick) {
        ++st.overruns;
        next_tick = Clock::now();  // skip the missed tick instead of bursting to catch up
      } else {
        std::this_thread::sleep_until(next_tick);
      }
    }
  }
}

void report(const Loop& loop, const Stats& st) {
  const Options& o = loop.opt;
  const std::size_t worst =
      static_cast<std::size_t>(std::max_element(st.t_total.begin(), st.t_total.end()) - st.t_total.begin());
  const SafetyConfig& s = loop.cfg.safety;
  char pace[64] = "back to back";
  if (o.rate_hz > 0) std::snprintf(pace, sizeof pace, "%.3g Hz", o.rate_hz);
  std::printf("embed_loop: %s, %d ticks at dt %.3g s (%s), %d threads\n", o.scenario.c_str(), o.steps, loop.dt, pace,
              o.threads);
  std::printf(
      "bounds: %zu cells (max_cells %zu), widest lane <= %d columns, %d obstacles (4 edges each), "
      "<= %d agents x %d predictions x %d steps, %d trajectories\n",
      loop.eng.grid().cell_count(), loop.cfg.max_cells, loop.cfg.max_columns, o.obstacles,
      loop.eng.safety().max_agents(), s.max_predictions_per_agent, loop.T, o.trajectories);
  std::printf("%-28s %10s %10s %10s\n", "latency (us)", "p50", "p99", "max");
  auto row = [](const char* name, const std::vector<double>& v) {
    std::printf("%-28s %10.0f %10.0f %10.0f\n", name, percentile(v, 0.5), percentile(v, 0.99),
                *std::max_element(v.begin(), v.end()));
  };
  row("grid engine (StepResult)", st.t_grid);
  row("Engine::step (grid+safety)", st.t_step);
  row("assess + select", st.t_assess);
  row("tick (inputs + all above)", st.t_total);
  std::printf("worst tick: %zu, %.0f us (step %.0f, assess %.0f), %d phantoms, %d visible obstacles\n", worst,
              st.t_total[worst], st.t_step[worst], st.t_assess[worst], st.phantoms[worst], st.visible[worst]);
  std::printf("phantoms per tick: max %d; heap allocations after the first tick: %ld",
              *std::max_element(st.phantoms.begin(), st.phantoms.end()), st.allocs_after_first);
  if (o.rate_hz > 0) std::printf("; overruns: %d of %d ticks", st.overruns, o.steps);
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (int status = 0; !parse_options(argc, argv, o, status)) return status;
  try {
    // Setup: everything that allocates happens here, before the loop.
    Loop loop(o);
    Stats st(o.steps);
    run(loop, st);
    report(loop, st);
    if (o.require_no_alloc && st.allocs_after_first != 0) {
      std::fprintf(stderr, "error: the loop allocated %ld times after the first tick\n", st.allocs_after_first);
      return 3;
    }
  } catch (const InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return kExitBadInput;
  }
  return 0;
}
