// The bad-input corpus (tests/data/bad) is rejected with "FILE:LINE: what",
// the lenient corpus (tests/data/lenient) is read, with the expected warnings.
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "test_util.hpp"
#include "umbra/commonroad.hpp"
#include "umbra/error.hpp"
#include "umbra/road_network.hpp"
#include "umbra/route.hpp"

namespace umbra {
namespace {

struct Row {
  std::string file;
  int line;
  std::string expect;
};

std::vector<std::vector<std::string>> read_tsv(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::vector<std::string> cols;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, '\t')) cols.push_back(c);
    rows.push_back(cols);
  }
  return rows;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

TEST(BadInput, EveryCorpusFileIsRejectedWithFileLineAndReason) {
  const std::string dir = test::source_dir() + "/tests/data/bad/";
  auto rows = read_tsv(dir + "MANIFEST.tsv");
  ASSERT_GE(rows.size(), 25u);
  for (const auto& r : rows) {
    SCOPED_TRACE(r[0]);
    const std::string path = dir + r[0];
    try {
      Scenario sc = read_commonroad_file(path);
      RoadNetwork net(sc);
      for (const PlanningProblem& pp : sc.planning_problems) plan_route(net, pp, path);
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      const std::string msg = e.what();
      EXPECT_EQ(msg.rfind(path, 0), 0u) << msg;  // starts with the file
      EXPECT_NE(lower(msg).find(r[2]), std::string::npos) << msg;
      const int want = std::stoi(r[1]);
      if (want > 0) {
        EXPECT_EQ(e.line(), want) << msg;
      }
    }
  }
}

TEST(BadInput, LenientCorpusIsReadWithWarnings) {
  const std::string dir = test::source_dir() + "/tests/data/lenient/";
  auto rows = read_tsv(dir + "MANIFEST.tsv");
  ASSERT_GE(rows.size(), 9u);
  for (const auto& r : rows) {
    SCOPED_TRACE(r[0]);
    Scenario sc;
    ASSERT_NO_THROW(sc = read_commonroad_file(dir + r[0]));
    if (r[1] == "-") {
      EXPECT_TRUE(sc.warnings.empty()) << (sc.warnings.empty() ? "" : sc.warnings.front());
    } else {
      bool found = false;
      for (const auto& w : sc.warnings) found |= lower(w).find(r[1]) != std::string::npos;
      EXPECT_TRUE(found);
    }
  }
}

TEST(BadInput, LimitsBoundMemory) {
  ReaderLimits lim;
  lim.max_file_bytes = 100;
  std::string big(200, ' ');
  EXPECT_THROW(read_commonroad_string(big, "big.xml", lim), InputError);
}

TEST(BadInput, MissingFileIsAnInputError) {
  try {
    read_commonroad_file("/nonexistent/x.xml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos);
  }
}

TEST(BadInput, DegenerateLaneletIsRejectedByTheNetwork) {
  const std::string xml = R"(<?xml version="1.0"?>
<commonRoad timeStepSize="0.1" commonRoadVersion="2020a">
  <lanelet id="1">
    <leftBound><point><x>0</x><y>0</y></point><point><x>0</x><y>0</y></point></leftBound>
    <rightBound><point><x>0</x><y>0</y></point><point><x>0</x><y>0</y></point></rightBound>
  </lanelet>
</commonRoad>)";
  Scenario sc = read_commonroad_string(xml, "deg.xml");
  try {
    RoadNetwork net(sc);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 3);
    EXPECT_NE(std::string(e.what()).find("degenerate"), std::string::npos);
  }
}

// Every file of the shipped samples validates without warnings.
TEST(Samples, DefaultScenarioIsCleanAndRoutable) {
  Scenario sc = read_commonroad_file(test::default_scenario());
  EXPECT_TRUE(sc.warnings.empty()) << (sc.warnings.empty() ? "" : sc.warnings.front());
  RoadNetwork net(sc);
  EXPECT_TRUE(net.warnings().empty());
  ASSERT_EQ(sc.planning_problems.size(), 1u);
  Route r = plan_route(net, sc.planning_problems[0], sc.file);
  EXPECT_TRUE(r.reaches_goal);
  int truck = 0;
  for (const Obstacle& o : sc.obstacles) truck += o.type == ObstacleType::Truck;
  EXPECT_EQ(truck, 1);
}

}  // namespace
}  // namespace umbra
