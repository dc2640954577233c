#include "umbra/ego_csv.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>

#include "csv_table.hpp"
#include "umbra/error.hpp"

namespace umbra {
namespace {
// Rows beyond this many are rejected: the ego CSV is read whole.
constexpr std::size_t kMaxCsvRows = 10'000'000;
// Positions beyond this are rejected as absurd (as the scenario readers do).
constexpr double kMaxAbsCoordinateM = 1e8;
}  // namespace

EgoPath read_ego_csv(const std::string& path) {
  std::ifstream in = csv::open_input(path, "ego CSV");
  return read_ego_csv(in, path);
}

EgoPath read_ego_csv(std::istream& in, const std::string& path) {
  csv::Table t(in, path, "ego CSV", {"step", "x", "y", "orientation", "velocity"}, kMaxCsvRows);
  EgoPath e;
  int last = -1;
  while (t.next()) {
    const double st = t.number("step");
    if (st != std::floor(st) || st < 0 || st > 1e7)
      throw InputError(path, t.line(), "step must be a whole number >= 0");
    if (static_cast<int>(st) <= last) throw InputError(path, t.line(), "steps must increase");
    last = static_cast<int>(st);
    const double x = t.number("x"), y = t.number("y");
    if (std::abs(x) > kMaxAbsCoordinateM || std::abs(y) > kMaxAbsCoordinateM)
      throw InputError(path, t.line(), "absurd ego position");
    e.steps.push_back(last);
    e.states.push_back({Vec2(x, y), t.number("orientation"), t.number("velocity")});
  }
  if (e.states.empty()) throw InputError(path, t.line(), "ego CSV has no rows");
  return e;
}

}  // namespace umbra
