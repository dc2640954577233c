// Paths and helpers shared by the tests.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace umbra::test {

inline std::string shared_scenarios() { return std::string(UMBRA_SHARED_DIR) + "/scenarios"; }
inline std::string source_dir() { return UMBRA_SOURCE_DIR; }
inline std::string tjunction() {
  return shared_scenarios() + "/OcclusionAwareMotionPlanning/T-Junction-left-turn.xml";
}
inline std::string default_scenario() { return source_dir() + "/samples/scenarios/umbra_t_junction.xml"; }

// Every CommonRoad file of the shared folder, sorted.
inline std::vector<std::string> all_shared_scenarios() {
  std::vector<std::string> out;
  namespace fs = std::filesystem;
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
  if (!fs::exists(dir)) return out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".xml") out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

#define UMBRA_REQUIRE_SHARED()                                                     \
  if (!std::filesystem::exists(::umbra::test::tjunction()))                        \
  GTEST_SKIP() << "shared scenarios not found at " << ::umbra::test::shared_scenarios()

}  // namespace umbra::test
