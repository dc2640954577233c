// Fuzzes the ego CSV reader (umbra run --ego FILE.csv): bad input must end in
// InputError, and every state read must be finite.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <sstream>

#include "umbra/ego_csv.hpp"
#include "umbra/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    umbra::EgoPath p = umbra::read_ego_csv(in, "fuzz.csv");
    if (p.steps.size() != p.states.size() || p.states.empty()) std::abort();
    for (std::size_t i = 0; i < p.states.size(); ++i) {
      const umbra::EgoState& e = p.states[i];
      if (!std::isfinite(e.position.x()) || !std::isfinite(e.position.y()) || !std::isfinite(e.orientation_rad) ||
          !std::isfinite(e.velocity_mps) || p.steps[i] < 0 || (i > 0 && p.steps[i] <= p.steps[i - 1]))
        std::abort();
    }
  } catch (const umbra::InputError&) {}
  return 0;
}
