// Fault and bad-input tests for every entry point (docs/reliability.md):
// files that are cut short, change or vanish while read, or are not files;
// NaN and inf in obstacle and ego states; an ego outside the map; no
// obstacles, no lanelets, 10,000 lanelets; budgets; degenerate lanelets.
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include "test_util.hpp"
#include "umbra/commonroad.hpp"
#include "umbra/config.hpp"
#include "umbra/config_yaml.hpp"
#include "umbra/ego_csv.hpp"
#include "umbra/error.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/octomap.hpp"
#include "umbra/polygon_occlusion.hpp"
#include "umbra/safety.hpp"

namespace umbra {
namespace {
namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
void write(const std::string& path, std::string_view text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
}
// A fresh directory per test (tests run in parallel under ctest).
std::string scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("umbra_faults_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

std::string pt(double x, double y) {
  std::ostringstream os;
  os.precision(17);
  os << "<point><x>" << x << "</x><y>" << y << "</y></point>";
  return os.str();
}
std::string lanelet(int id, const std::vector<std::pair<double, double>>& left,
                    const std::vector<std::pair<double, double>>& right, const std::string& extra = "") {
  std::string s = "<lanelet id=\"" + std::to_string(id) + "\"><leftBound>";
  for (auto [x, y] : left) s += pt(x, y);
  s += "</leftBound><rightBound>";
  for (auto [x, y] : right) s += pt(x, y);
  return s + "</rightBound>" + extra + "<laneletType>urban</laneletType></lanelet>\n";
}
std::string scenario(const std::string& body) {
  return "<?xml version=\"1.0\"?>\n<commonRoad timeStepSize=\"0.1\" commonRoadVersion=\"2020a\">\n" + body +
         "</commonRoad>\n";
}
const std::string kStraight = scenario(lanelet(1, {{0, 2}, {50, 2}}, {{0, -2}, {50, -2}}));

// ---- files cut short, changing, vanishing, or not files ---------------------

// Every prefix (in steps) of the bundled scenario: a scenario or InputError.
TEST(Faults, TruncatedScenarioAtAnyLengthIsAScenarioOrAnInputError) {
  const std::string full = slurp(test::default_scenario()), dir = scratch("trunc");
  ASSERT_GT(full.size(), 10000u);
  int rejected = 0, read = 0;
  for (std::size_t n = 0; n < full.size(); n += 997) {
    const std::string path = dir + "/cut.xml";
    write(path, std::string_view(full).substr(0, n));
    try {
      Scenario sc = read_commonroad_file(path);
      RoadNetwork net(sc);
      ++read;
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(path, 0), 0u) << e.what();
      ++rejected;
    }
  }
  EXPECT_GT(rejected, 100);  // a cut inside the XML is malformed
  EXPECT_EQ(read, 0);        // the closing tag is the last thing in the file
  fs::remove_all(dir);
}

// A writer rewrites, truncates and deletes the file while it is read: each
// read gives a scenario or InputError, never a crash or another exception.
TEST(Faults, ScenarioChangingOrVanishingWhileReadIsAScenarioOrAnInputError) {
  const std::string full = slurp(test::default_scenario()), dir = scratch("race");
  const std::string path = dir + "/moving.xml";
  write(path, full);
  std::atomic<bool> stop{false};
  std::thread writer([&] {
    for (int i = 0; !stop; ++i) {
      switch (i % 4) {
        case 0: write(path, full); break;
        case 1: write(path, std::string_view(full).substr(0, full.size() / 3)); break;
        case 2: fs::resize_file(path, full.size() / 2); break;  // may throw if deleted: caught below
        case 3: fs::remove(path); break;
      }
    }
  });
  int ok = 0, rejected = 0;
  for (int k = 0; k < 300; ++k) {
    try {
      read_commonroad_file(path);
      ++ok;
    } catch (const InputError&) {
      ++rejected;
    }
  }
  stop = true;
  writer.join();
  EXPECT_EQ(ok + rejected, 300);
  fs::remove_all(dir);
}

TEST(Faults, NotARegularFileIsAClearErrorAndAFifoDoesNotBlock) {
  const std::string dir = scratch("special");
  const std::string fifo = dir + "/pipe.xml";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  for (const std::string& p : {dir, fifo, std::string("/dev/null")}) {
    SCOPED_TRACE(p);
    try {
      read_commonroad_file(p);
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("not a regular file"), std::string::npos) << e.what();
    }
    for (auto f :
         {+[](const std::string& q) { config_from_yaml_file(q); }, +[](const std::string& q) { read_ego_csv(q); }}) {
      try {
        f(p);
        ADD_FAILURE() << "accepted";
      } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("not a regular file"), std::string::npos) << e.what();
      }
    }
  }
  EXPECT_THROW(read_commonroad_file(dir + "/gone.xml"), InputError);
  EXPECT_THROW(config_from_yaml_file(dir + "/gone.yaml"), InputError);
  EXPECT_THROW(read_ego_csv(dir + "/gone.csv"), InputError);
  fs::remove_all(dir);
}

TEST(Faults, TruncatedOrChangingEgoCsvAndConfigAreInputErrors) {
  const std::string dir = scratch("csv");
  std::string csv = "step,x,y,orientation,velocity\n";
  for (int i = 0; i < 200; ++i) csv += std::to_string(i) + "," + std::to_string(i * 0.5) + ",1.25,0.1,5\n";
  // Cut anywhere: a shorter path or a clear error (a row cut in a number
  // still parses as a shorter number; that is what the file then says).
  for (std::size_t n = 0; n < csv.size(); n += 7) {
    std::istringstream in(csv.substr(0, n));
    try {
      EgoPath p = read_ego_csv(in, "cut.csv");
      EXPECT_LE(p.states.size(), 200u);
    } catch (const InputError&) {}
  }
  const std::string yaml = config_to_yaml(EngineConfig{});
  for (std::size_t n = 0; n < yaml.size(); n += 5) {
    try {
      config_from_yaml_string(yaml.substr(0, n), "cut.yaml");
    } catch (const InputError&) {}
  }
  // Both files rewritten and deleted while read.
  const std::string cp = dir + "/ego.csv", yp = dir + "/c.yaml";
  std::atomic<bool> stop{false};
  std::thread writer([&] {
    for (int i = 0; !stop; ++i) {
      write(cp, i % 2 ? std::string_view(csv).substr(0, csv.size() / 2) : csv);
      write(yp, i % 2 ? std::string_view(yaml).substr(0, yaml.size() / 2) : yaml);
      if (i % 3 == 0) {
        fs::remove(cp);
        fs::remove(yp);
      }
    }
  });
  for (int k = 0; k < 300; ++k) {
    try {
      read_ego_csv(cp);
    } catch (const InputError&) {}
    try {
      config_from_yaml_file(yp);
    } catch (const InputError&) {}
  }
  stop = true;
  writer.join();
  fs::remove_all(dir);
}

TEST(Faults, ConfigLargerThanAMegabyteIsRejectedUnread) {
  const std::string dir = scratch("bigyaml");
  write(dir + "/big.yaml", "# " + std::string(2 << 20, 'x') + "\n");
  try {
    config_from_yaml_file(dir + "/big.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("larger than"), std::string::npos);
  }
  fs::remove_all(dir);
}

TEST(Faults, TruncatedOctoMapIsAnInputErrorOrFewerOutlines) {
  octomap::OcTree tree(0.2);
  for (double y = -3; y <= 3; y += 0.1) tree.updateNode(octomap::point3d(20.f, static_cast<float>(y), 1.5f), true);
  tree.updateInnerOccupancy();
  const std::string dir = scratch("bt"), path = dir + "/wall.bt";
  ASSERT_TRUE(tree.writeBinary(path));
  const std::string full = slurp(path);
  const std::size_t all = octomap_segments(path, 1.5, 1.0).size();
  for (std::size_t n = 0; n < full.size(); n += std::max<std::size_t>(1, full.size() / 97)) {
    write(dir + "/cut.bt", std::string_view(full).substr(0, n));
    try {
      EXPECT_LE(octomap_segments(dir + "/cut.bt", 1.5, 1.0).size(), all);
    } catch (const InputError&) {}
  }
  fs::remove_all(dir);
}

// ---- engine inputs: NaN, inf, far away, nothing, very many ------------------

struct Small {
  Scenario sc;
  RoadNetwork net;
  GridOcclusion eng;
  explicit Small(const std::string& xml, EngineConfig cfg = {})
      : sc(read_commonroad_string(xml, "small.xml")), net(sc), eng(net, cfg, sc.dt_s, "small.xml") {
    eng.set_obstacle_capacity(4);
  }
};

TEST(Faults, NonFiniteOrFarEgoStateIsRejectedByStep) {
  Small s(kStraight);
  Outlines none;
  for (EgoState e : {EgoState{Vec2(kNaN, 0), 0, 0}, EgoState{Vec2(0, kInf), 0, 0}, EgoState{Vec2(10, 0), kNaN, 0},
                     EgoState{Vec2(10, 0), -kInf, 0}, EgoState{Vec2(10, 0), 0, kNaN}, EgoState{Vec2(1e300, 0), 0, 0},
                     EgoState{Vec2(0, -2e9), 0, 0}}) {
    try {
      s.eng.step(0, e, none, none);
      ADD_FAILURE() << "accepted " << e.position.transpose() << " " << e.orientation_rad;
    } catch (const InputError& err) {
      EXPECT_NE(std::string(err.what()).find("small.xml: step 0: ego state"), std::string::npos) << err.what();
    }
  }
  // A rejected step leaves the engine usable.
  StepResult r = s.eng.step(1, EgoState{Vec2(10, 0), 0, 5}, none, none);
  EXPECT_NEAR(r.visible_area_m2, 200.0, 1.0);
}

TEST(Faults, EgoFarOutsideTheMapSeesNothingAndStaysFinite) {
  Small s(kStraight);
  Outlines none;
  for (int t = 0; t < 5; ++t) {
    StepResult r = s.eng.step(t, EgoState{Vec2(1e6, -3e7), 1.0, 5}, none, none);
    EXPECT_EQ(r.visible_area_m2, 0.0);
    EXPECT_EQ(r.occluded_area_m2, 0.0);  // nothing of the road is in range
    EXPECT_NEAR(r.occluded_area_all_m2, s.eng.road_area_m2(), 1e-6);
  }
}

TEST(Faults, NonFiniteOutlinesAreIgnored) {
  Small s(kStraight);
  Outlines none, bad;
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const Vec2 a = s.eng.to_local(Vec2(20, -1)), b = s.eng.to_local(Vec2(20, 1));
  const float ax = static_cast<float>(a.x()), ay = static_cast<float>(a.y()), by = static_cast<float>(b.y());
  for (auto seg : std::vector<std::array<float, 4>>{
           {nan, ay, ax, by}, {ax, inf, ax, by}, {ax, ay, -inf, by}, {ax, ay, 3e38f, by}, {ax, ay, ax, nan}}) {
    bad.segments.push_back({seg[0], seg[1], seg[2], seg[3], 0});
  }
  for (auto c :
       std::vector<std::array<float, 3>>{{nan, ay, 1}, {ax, ay, nan}, {ax, ay, -1}, {ax, ay, 0}, {ax, ay, inf}}) {
    bad.circles.push_back({c[0], c[1], c[2], 1});
  }
  const EgoState ego{Vec2(5, 0), 0, 5};
  StepResult clean = s.eng.step(0, ego, none, none);
  s.eng.reset();
  StepResult r = s.eng.step(0, ego, bad, bad);
  EXPECT_EQ(r.visible_area_m2, clean.visible_area_m2);
  EXPECT_EQ(r.occluded_area_m2, clean.occluded_area_m2);
  EXPECT_EQ(r.visible_obstacles, 0);
  // The same edge with finite coordinates does occlude (the test could fail).
  Outlines good;
  good.segments = {{ax, ay, ax, by, 0}};
  s.eng.reset();
  EXPECT_LT(s.eng.step(0, ego, good, good).visible_area_m2, clean.visible_area_m2 - 10);
}

TEST(Faults, ZeroObstaclesAndZeroLaneletsWork) {
  Small s(kStraight);
  Outlines none;
  StepResult r = s.eng.step(0, EgoState{Vec2(25, 0), 0, 0}, none, none);
  EXPECT_NEAR(r.visible_area_m2, 200.0, 1.0);  // the whole lane is within 60 m
  EXPECT_EQ(r.visible_obstacles, 0);
  Scenario empty = read_commonroad_string(scenario(""), "empty.xml");
  RoadNetwork net(empty);
  GridOcclusion eng(net, EngineConfig{}, empty.dt_s);
  EXPECT_EQ(eng.cell_count(), 0u);
  StepResult e = eng.step(0, EgoState{Vec2(0, 0), 0, 0}, none, none);
  EXPECT_EQ(e.visible_area_m2, 0.0);
  EXPECT_EQ(e.occluded_area_all_m2, 0.0);
}

// 100 roads of 100 lanelets (10 m x 3.5 m each, chained by successors).
std::string many_lanelets(int roads, int per_road) {
  std::string body;
  body.reserve(static_cast<std::size_t>(roads * per_road) * 400);
  for (int r = 0; r < roads; ++r)
    for (int k = 0; k < per_road; ++k) {
      const int id = r * per_road + k + 1;
      const double x0 = 10.0 * k, x1 = x0 + 10, y = 10.0 * r;
      body += lanelet(id, {{x0, y + 1.75}, {x1, y + 1.75}}, {{x0, y - 1.75}, {x1, y - 1.75}},
                      k + 1 < per_road ? "<successor ref=\"" + std::to_string(id + 1) + "\"/>" : "");
    }
  return scenario(body);
}

TEST(Faults, TenThousandLaneletsLoadAndStepInReasonableTime) {
  const auto t0 = std::chrono::steady_clock::now();
  Scenario sc = read_commonroad_string(many_lanelets(100, 100), "many.xml");
  ASSERT_EQ(sc.lanelets.size(), 10000u);
  RoadNetwork net(sc);
  EngineConfig cfg;
  cfg.resolution_m = 0.5;
  GridOcclusion eng(net, cfg, sc.dt_s, "many.xml");
  EXPECT_EQ(eng.cell_count(), 10000u * 20 * 7);
  Outlines none;
  for (int t = 0; t < 5; ++t) {
    StepResult r = eng.step(t, EgoState{Vec2(500, 495), 0, 5}, none, none);
    EXPECT_TRUE(std::isfinite(r.occluded_area_all_m2));
    EXPECT_NEAR(r.occluded_area_all_m2 + r.visible_area_m2, 10000 * 35.0, 1.0) << t;  // no occluders: seen or not
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  RecordProperty("seconds", std::to_string(s));
  std::printf("10,000 lanelets: read, network, engine, 5 steps in %.2f s\n", s);
  EXPECT_LT(s, 120.0);  // a hang guard; Release takes about a second (docs/reliability.md)
}

// 1,000 lanelets stacked on one spot: a million overlap candidates and 16
// million overlap links at the default budget's scale. A small budget must
// stop it with a clear error rather than build them.
TEST(Faults, StackedLaneletsHitTheBudgetNotTheMemory) {
  std::string body;
  for (int i = 1; i <= 1000; ++i) body += lanelet(i, {{0, 0.5}, {1, 0.5}}, {{0, -0.5}, {1, -0.5}});
  Scenario sc = read_commonroad_string(scenario(body), "stack.xml");
  RoadNetwork net(sc);
  EngineConfig cfg;
  cfg.max_cells = 1'000'000;
  try {
    GridOcclusion eng(net, cfg, sc.dt_s, "stack.xml");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("overlapping lanelets need more than 1000000"), std::string::npos) << e.what();
  }
}

TEST(Faults, BudgetsAreCheckedBeforeAllocating) {
  Scenario sc = read_commonroad_file(test::default_scenario());
  RoadNetwork net(sc);
  auto message = [&](EngineConfig cfg, double dt = 0.1) -> std::string {
    try {
      GridOcclusion eng(net, cfg, dt, "x.xml");
    } catch (const InputError& e) {
      return e.what();
    }
    return "accepted";
  };
  EngineConfig fine;
  fine.resolution_m = 1e-4;      // ~5e11 cells
  fine.max_columns = 1'000'000;  // else the columns budget refuses it first
  EXPECT_NE(message(fine).find("max_cells"), std::string::npos);
  EngineConfig far;
  far.sensor_range_m = 1e7;  // 6.4e8 bins
  EXPECT_NE(message(far).find("angular bins"), std::string::npos);
  EngineConfig threads;
  threads.threads = 1'000'000;
  EXPECT_NE(message(threads).find("threads"), std::string::npos);
  EngineConfig fov;
  fov.sensor_fov_deg = kNaN;
  EXPECT_NE(message(fov).find("sensor_fov_deg"), std::string::npos);
  EngineConfig fast;
  fast.speed_urban_mps = 1e300;  // finite: the shift is capped, results stay finite
  EXPECT_EQ(message(fast), "accepted");
  // A bad time step is misuse of the API (files with one are rejected by the
  // reader), the same type in every part that takes one.
  for (double dt : {kNaN, 0.0, -0.1, kInf}) {
    EXPECT_THROW(GridOcclusion(net, EngineConfig{}, dt, "x.xml"), std::invalid_argument) << dt;
    EXPECT_THROW(PolygonOcclusion(net, EngineConfig{}, dt, "x.xml"), std::invalid_argument) << dt;
  }
  GridOcclusion grid(net, EngineConfig{}, 0.1, "x.xml");
  EXPECT_THROW(SafetyModule(grid, SafetyConfig{}, kNaN, 4), std::invalid_argument);
  // A time step of an hour (the reader's limit) with a huge speed limit
  // saturates instead of sizing buffers by it.
  EngineConfig lim;
  lim.speed_from_limit = true;
  lim.update_every = 1'000'000;
  GridOcclusion eng(net, lim, 3600.0, "x.xml");
  Outlines none;
  const Vec2 c = 0.5 * (net.bounds().lo + net.bounds().hi);
  for (int t = 0; t < 3; ++t) {
    StepResult r = eng.step(t * 1'000'000, EgoState{c, 0, 0}, none, none);
    EXPECT_TRUE(std::isfinite(r.occluded_area_all_m2));
    EXPECT_LE(r.occluded_area_all_m2, eng.road_area_m2() + 1e-6);
  }
}

TEST(Faults, SelfIntersectingLaneletWarnsAndStaysFinite) {
  // The bounds cross in the middle (a bow tie): usable, with a warning.
  Small s(scenario(lanelet(1, {{0, 2}, {10, 2}, {20, -2}, {30, -2}}, {{0, -2}, {10, -2}, {20, 2}, {30, 2}})));
  ASSERT_FALSE(s.net.warnings().empty());
  EXPECT_NE(s.net.warnings()[0].find("fold back or cross"), std::string::npos);
  Outlines none;
  for (int t = 0; t < 10; ++t) {
    StepResult r = s.eng.step(t, EgoState{Vec2(t, 0), 0, 1}, none, none);
    EXPECT_TRUE(std::isfinite(r.visible_area_m2) && std::isfinite(r.occluded_area_all_m2));
    EXPECT_GE(r.visible_area_m2, 0.0);
  }
  // Zero width (bounds on top of each other) and zero length are rejected.
  for (const std::string& xml : {scenario(lanelet(1, {{0, 0}, {10, 0}}, {{0, 0}, {10, 0}})),
                                 scenario(lanelet(1, {{5, 1}, {5, 1}}, {{5, -1}, {5, -1}}))}) {
    Scenario sc = read_commonroad_string(xml, "deg.xml");
    EXPECT_THROW(RoadNetwork net(sc), InputError);
  }
}

}  // namespace
}  // namespace umbra
