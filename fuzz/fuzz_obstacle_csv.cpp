// Fuzzes the object-list reader (umbra run --obstacles FILE.csv): bad input
// must end in InputError; every obstacle read has a usable shape, finite
// poses at each of its steps, and steps that increase.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <sstream>

#include "umbra/error.hpp"
#include "umbra/obstacle_csv.hpp"

namespace {

bool usable(const umbra::ShapePrimitive& s) {
  using K = umbra::ShapePrimitive::Kind;
  if (s.kind == K::Rectangle) return s.length_m > 0 && s.width_m > 0;
  if (s.kind == K::Circle) return s.radius_m > 0;
  return s.points.size() >= 3;
}

void check(const umbra::Obstacle& o) {
  if (o.shape.size() != 1 || !usable(o.shape[0])) std::abort();
  const int last = o.role == umbra::ObstacleRole::Static ? o.first_step() : o.last_step();
  // Bounded: a fuzzed step range of millions would only slow the fuzzer.
  for (int t = o.first_step(); t <= last && t < o.first_step() + 64; ++t) {
    const auto p = o.pose_at(t);
    if (!p || !std::isfinite(p->position.x()) || !std::isfinite(p->position.y()) ||
        !std::isfinite(p->orientation_rad) || !std::isfinite(p->velocity_mps))
      std::abort();
  }
  double prev = o.initial_state.time_step->lo;
  for (const umbra::State& s : o.trajectory) {
    if (s.time_step->lo <= prev) std::abort();
    prev = s.time_step->lo;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  std::vector<std::string> warnings;
  try {
    for (const umbra::Obstacle& o : umbra::read_obstacle_csv(in, "fuzz.csv", warnings)) check(o);
  } catch (const umbra::InputError&) {}
  return 0;
}
