// Profiles and the configuration's YAML: the paper profile is the default,
// strict differs exactly where docs/safety.md says, and YAML starts from the
// profile it names.
#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "umbra/config.hpp"
#include "umbra/config_yaml.hpp"
#include "umbra/error.hpp"
#include "umbra/memory.hpp"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace umbra {
namespace {

// key -> value of every line of config_to_yaml().
std::map<std::string, std::string> values(const EngineConfig& c) {
  std::map<std::string, std::string> out;
  std::istringstream in(config_to_yaml(c));
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    const auto colon = line.find(": "), hash = line.find("  # ");
    out[line.substr(0, colon)] = line.substr(colon + 2, hash - colon - 2);
  }
  return out;
}

TEST(Profiles, PaperIsTheDefault) {
  EXPECT_EQ(values(profile_config("paper")), values(EngineConfig{}));
  EXPECT_EQ(EngineConfig{}.profile, "paper");
}

TEST(Profiles, StrictDiffersExactlyInItsDocumentedChoices) {
  const auto paper = values(profile_config("paper")), strict = values(profile_config("strict"));
  std::set<std::string> differ;
  for (const auto& [k, v] : paper)
    if (strict.at(k) != v) differ.insert(k);
  const std::set<std::string> expected = {"profile",
                                          "harm_parties",
                                          "vehicle_fit",
                                          "vehicle_order",
                                          "vehicle_search_begin_m",
                                          "vehicle_point_min_ahead_m",
                                          "pedestrians_on_walkable",
                                          "pedestrians_behind_buildings",
                                          "fallback"};
  EXPECT_EQ(differ, expected);
  // The parity table lists the same parameters, one row each.
  const std::string md = profiles_markdown();
  for (const std::string& k : expected) EXPECT_NE(md.find("| `" + k + "` |"), std::string::npos) << k;
  EXPECT_EQ(static_cast<std::size_t>(std::count(md.begin(), md.end(), '\n')), expected.size() + 2);
}

TEST(Profiles, YamlStartsFromItsProfileAndOverridesIt) {
  const EngineConfig c = config_from_yaml_string("profile: strict\nharm_parties: phantom\n", "t.yaml");
  EXPECT_EQ(c.profile, "strict");
  EXPECT_EQ(c.safety.harm_parties, "phantom");  // overridden
  EXPECT_EQ(c.safety.vehicle_fit, "whole");     // from strict
  // The caller's profile is the base when the file names none; the file's key wins.
  EXPECT_EQ(config_from_yaml_string("r_max: 0.2\n", "t.yaml", "strict").safety.vehicle_fit, "whole");
  EXPECT_EQ(config_from_yaml_string("profile: paper\n", "t.yaml", "strict").safety.vehicle_fit, "partial");
  // Every printed configuration reads back to itself.
  for (const char* p : kProfiles) {
    const EngineConfig a = profile_config(p);
    EXPECT_EQ(values(config_from_yaml_string(config_to_yaml(a), "round.yaml")), values(a)) << p;
  }
}

TEST(Profiles, BadNamesAndChoicesAreInputErrors) {
  EXPECT_THROW(profile_config("lenient"), std::invalid_argument);
  EXPECT_THROW(config_from_yaml_string("profile: lenient\n", "t.yaml"), InputError);
  EXPECT_THROW(config_from_yaml_string("r_max: 0.1\n", "t.yaml", "lenient"), InputError);
  EXPECT_THROW(config_from_yaml_string("vehicle_fit: most\n", "t.yaml"), InputError);
  EXPECT_THROW(config_from_yaml_string("harm_parties: ego\n", "t.yaml"), InputError);
  EXPECT_THROW(config_from_yaml_string("fallback: random\n", "t.yaml"), InputError);
  EXPECT_THROW(config_from_yaml_string("cadence_steps: 0\n", "t.yaml"), InputError);
  EXPECT_THROW(config_from_yaml_string("vehicle_search_begin_m: 60\n", "t.yaml"), InputError);
  try {
    config_from_yaml_string("a: 1\nprofile: lenient\n", "t.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("t.yaml:2"), std::string::npos) << e.what();
  }
}

// retain_freed_memory (umbra/memory.hpp): a block below
// kLargestHeapBlockBytes comes from the heap, not a mapping of its own, and
// freeing it hands nothing back to the kernel. Without the setting glibc
// maps an 8 MiB block by itself (or trims the heap when it is freed).
// ctest runs each test in a process of its own, so no earlier test's frees
// have raised glibc's dynamic threshold first.
TEST(Memory, FreedBlocksStayInTheProcess) {
#if !defined(__GLIBC__) || defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  GTEST_SKIP() << "glibc's allocator only (the sanitizers bring their own)";
#else
  ASSERT_TRUE(retain_freed_memory());
  constexpr std::size_t kBlock = std::size_t{8} << 20;
  static_assert(kBlock < kLargestHeapBlockBytes && kBlock < kRetainedFreeBytes);
  const struct mallinfo2 before = mallinfo2();
  char* p = static_cast<char*>(std::malloc(kBlock));
  ASSERT_NE(p, nullptr);
  std::memset(p, 1, kBlock);
  asm volatile("" : : "r"(p) : "memory");  // the block escapes: not elided
  const struct mallinfo2 during = mallinfo2();
  std::free(p);
  const struct mallinfo2 after = mallinfo2();
  EXPECT_EQ(during.hblkhd, before.hblkhd) << "the block has a mapping of its own";
  EXPECT_GE(during.arena, kBlock);
  EXPECT_EQ(after.arena, during.arena) << "freeing the block trimmed the heap";
#endif
}

}  // namespace
}  // namespace umbra
