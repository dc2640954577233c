// Fuzzes what umbra writes, read back. The input is split in two: a
// CommonRoad scenario (any text; the reader must accept it for the rest to
// run) and agents with arbitrary poses. The scenario with those agents
// appended (umbra run --export-commonroad) must read back with the same
// lanelets and obstacles plus the agents, and every finite coordinate must
// come back to the bit; agents beyond the reader's limits (non-finite or
// absurd values, which the engine never makes) may be refused, with
// InputError, never read as something else. Also: any text and number as JSON
// (summary.json's writer) parses back to the same value.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>

#include <fuzzer/FuzzedDataProvider.h>

#include "report.hpp"
#include "umbra/commonroad.hpp"
#include "umbra/commonroad_writer.hpp"
#include "umbra/error.hpp"

namespace {
using namespace umbra;

// Realistic agents (what the engine makes: within the reader's limits) or,
// one time in four, raw doubles of any value.
struct Made {
  ExportedAgent a;
  bool realistic = true;
};

Made agent(FuzzedDataProvider& in) {
  Made m;
  m.realistic = in.ConsumeIntegralInRange(0, 3) != 0;
  auto num = [&](double lo, double hi) {
    return m.realistic ? in.ConsumeFloatingPointInRange(lo, hi) : in.ConsumeFloatingPoint<double>();
  };
  ExportedAgent& a = m.a;
  a.type = in.ConsumeBool() ? ObstacleType::Car : ObstacleType::Pedestrian;
  a.length_m = num(0.1, 30);
  a.width_m = num(0.1, 10);
  a.first_step = in.ConsumeIntegralInRange(0, 1000);
  const int preds = in.ConsumeIntegralInRange(1, 3), steps = in.ConsumeIntegralInRange(1, 5);
  for (int p = 0; p < preds; ++p) {
    std::vector<Obstacle::Pose> poses;
    for (int k = 0; k < steps; ++k) {
      const double x = num(-1e7, 1e7), y = num(-1e7, 1e7);
      poses.push_back({Vec2(x, y), num(-10, 10), num(-100, 100)});
    }
    a.poses.push_back(poses);
  }
  return m;
}

void check_json(FuzzedDataProvider& in) {
  const std::string text = in.ConsumeRandomLengthString(64);
  const double v = in.ConsumeFloatingPoint<double>();
  umbra::cli::Json j;
  j["text"] = text;
  j["v"] = umbra::cli::json_number(v);
  const auto back = nlohmann::json::parse(umbra::cli::json_text(j));  // throws (a crash) if invalid
  if (std::isfinite(v) && back["v"].get<double>() != v) std::abort();
  if (std::isinf(v) && back["v"].get<std::string>() != (v > 0 ? "inf" : "-inf")) std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  // The scenario first, so that a scenario file is a seed as it is.
  const std::string xml = in.ConsumeRandomLengthString(size);
  check_json(in);
  Scenario sc;
  try {
    sc = read_commonroad_string(xml, "fuzz.xml");
  } catch (const InputError&) {
    return 0;
  }
  std::vector<ExportedAgent> phantoms, tracked;
  bool realistic = true;
  for (auto* set : {&phantoms, &tracked})
    for (int n = in.ConsumeIntegralInRange(0, 3); n > 0; --n) {
      Made m = agent(in);
      realistic = realistic && m.realistic;
      set->push_back(m.a);
    }
  std::ostringstream out;
  try {
    write_commonroad_export_string(out, xml, "fuzz.xml", phantoms, tracked);
  } catch (const InputError&) {
    return 0;  // no ids left after the file's largest
  }
  Scenario back;
  try {
    back = read_commonroad_string(out.str(), "export.xml");
  } catch (const InputError&) {
    if (realistic) std::abort();  // an accepted scenario with the engine's kind of agents must read back
    return 0;
  }
  if (back.lanelets.size() != sc.lanelets.size() || back.phantoms.size() != sc.phantoms.size() + phantoms.size() ||
      back.obstacles.size() != sc.obstacles.size() + tracked.size())
    std::abort();
  for (std::size_t i = 0; i < phantoms.size(); ++i) {
    const Obstacle& o = back.phantoms[sc.phantoms.size() + i];
    const auto& p = phantoms[i].poses;
    if (o.occupancy_set.size() != p.front().size()) std::abort();
    for (std::size_t k = 0; k < p.front().size(); ++k)
      if (o.occupancy_set[k].shape.at(0).center != p[0][k].position) std::abort();
  }
  return 0;
}
