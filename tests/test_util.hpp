// Paths and helpers shared by the tests.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

namespace umbra::test {

inline std::string shared_scenarios() { return std::string(UMBRA_SHARED_DIR) + "/scenarios"; }
// Built with UMBRA_REQUIRE_SHARED_DATA (CI): a missing shared folder fails
// the tests that need it instead of skipping them.
inline constexpr bool kSharedRequired = UMBRA_SHARED_REQUIRED;
// For helpers that list shared files: records a failure when the folder is
// required and missing (an empty list would let a loop pass silently).
inline void note_missing_shared() {
  if (kSharedRequired && !std::filesystem::exists(shared_scenarios()))
    ADD_FAILURE() << "shared scenarios required (UMBRA_REQUIRE_SHARED_DATA) but not found at " << shared_scenarios();
}
inline std::string source_dir() { return UMBRA_SOURCE_DIR; }
inline std::string tjunction() { return shared_scenarios() + "/OcclusionAwareMotionPlanning/T-Junction-left-turn.xml"; }
inline std::string default_scenario() { return source_dir() + "/samples/scenarios/umbra_t_junction.xml"; }

// Every CommonRoad file of the shared folder, sorted.
inline std::vector<std::string> all_shared_scenarios() {
  std::vector<std::string> out;
  namespace fs = std::filesystem;
  note_missing_shared();
  if (!fs::exists(shared_scenarios())) return out;
  for (const auto& e : fs::recursive_directory_iterator(shared_scenarios()))
    if (e.path().extension() == ".xml") out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

inline std::vector<std::string> evaluation_scenarios() {
  std::vector<std::string> out;
  namespace fs = std::filesystem;
  const std::string dir = shared_scenarios() + "/OcclusionAwareMotionPlanning/evaluation_occlusion_tracking";
  note_missing_shared();
  if (!fs::exists(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".xml") out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

// A scenario of straight lanelets along x, given as "x0 x1 y0 y1 type
// successor-index" rows, plus optional static boxes "cx cy length width".
inline std::string straight_scenario(
    const std::vector<std::tuple<double, double, double, double, std::string, int>>& lanes,
    const std::vector<std::array<double, 4>>& boxes = {}) {
  std::string x = "<?xml version=\"1.0\"?>\n<commonRoad timeStepSize=\"0.1\" commonRoadVersion=\"2020a\">\n";
  int id = 1;
  auto pt = [](double a, double b) {
    return "<point><x>" + std::to_string(a) + "</x><y>" + std::to_string(b) + "</y></point>";
  };
  for (const auto& [x0, x1, y0, y1, type, succ] : lanes) {
    x += "<lanelet id=\"" + std::to_string(id) + "\"><leftBound>" + pt(x0, y1) + pt(x1, y1) +
         "</leftBound><rightBound>" + pt(x0, y0) + pt(x1, y0) + "</rightBound>";
    if (succ > 0) x += "<successor ref=\"" + std::to_string(succ) + "\"/>";
    x += "<laneletType>" + type + "</laneletType></lanelet>\n";
    ++id;
  }
  int oid = 100;
  for (const auto& b : boxes) {
    x += "<staticObstacle id=\"" + std::to_string(oid++) + "\"><type>parkedVehicle</type><shape><rectangle><length>" +
         std::to_string(b[2]) + "</length><width>" + std::to_string(b[3]) +
         "</width></rectangle></shape><initialState><position>" + pt(b[0], b[1]) +
         "</position><orientation><exact>0</exact></orientation><time><exact>0</exact></time></initialState></"
         "staticObstacle>\n";
  }
  return x + "</commonRoad>\n";
}

#define UMBRA_REQUIRE_SHARED()                                                          \
  if (std::filesystem::exists(::umbra::test::tjunction())) {                            \
  } else if (::umbra::test::kSharedRequired)                                            \
    FAIL() << "shared scenarios required (UMBRA_REQUIRE_SHARED_DATA) but not found at " \
           << ::umbra::test::shared_scenarios();                                        \
  else GTEST_SKIP() << "shared scenarios not found at " << ::umbra::test::shared_scenarios()

}  // namespace umbra::test
