#include "options.hpp"

#include <cmath>
#include <limits>
#include <sstream>

#include "umbra/config_yaml.hpp"

namespace umbra::cli {

std::string option_value(const std::vector<std::string>& args, std::size_t& i) {
  if (i + 1 >= args.size()) throw UsageError(args[i] + " needs a value");
  return args[++i];
}

double parse_number(const std::string& opt, const std::string& v, bool allow_inf) {
  if (allow_inf && (v == "inf" || v == "infinity")) return std::numeric_limits<double>::infinity();
  try {
    std::size_t pos = 0;
    const double d = std::stod(v, &pos);
    if (pos != v.size() || !std::isfinite(d)) throw std::invalid_argument("");
    return d;
  } catch (const std::exception&) {
    throw UsageError(opt + " needs a number, got '" + v + "'");
  }
}

bool parse_on_off(const std::string& opt, const std::string& v) {
  if (v != "on" && v != "off") throw UsageError(opt + " takes on or off");
  return v == "on";
}

EngineConfig base_config(const std::vector<std::string>& args, std::string* config_file) {
  std::string profile = "paper", file;
  for (std::size_t i = 0; i + 1 < args.size(); ++i) {
    if (args[i] == "--profile") profile = args[i + 1];
    if (args[i] == "--config") file = args[i + 1];
  }
  bool known = false;
  for (const char* p : kProfiles) known = known || profile == p;
  if (!known) throw UsageError("--profile takes paper or strict, got '" + profile + "'");
  if (config_file) *config_file = file;
  return file.empty() ? profile_config(profile) : config_from_yaml_file(file, profile);
}

int parse_cadence(const std::string& v) {
  const double k = parse_number("--cadence", v);
  if (k < 1 || k > 100 || k != std::floor(k)) throw UsageError("--cadence takes a whole number of steps in [1, 100]");
  return static_cast<int>(k);
}

void check_variant(const std::string& v) {
  if (v != "grid" && v != "polygon") throw UsageError("--variant takes grid or polygon, got '" + v + "'");
}

DriveMode parse_mode(const std::string& s) {
  if (s == "ours") return DriveMode::Ours;
  if (s == "notrack") return DriveMode::NoTrack;
  if (s == "baseline") return DriveMode::Baseline;
  if (s == "omniscient") return DriveMode::Omniscient;
  if (s == "frenetix-occlusion") return DriveMode::FrenetixOcclusion;
  throw UsageError("--mode takes ours, notrack, baseline, omniscient or frenetix-occlusion, got '" + s + "'");
}

AddedAgent parse_added_agent(const std::string& s) {
  std::vector<std::string> f;
  std::stringstream ss(s);
  for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
  if (f.size() != 5 && f.size() != 6)
    throw UsageError("--add-agent takes TYPE,x,y,velocity,step[,orientation], got '" + s + "'");
  AddedAgent a;
  const std::string& t = f[0];
  if (t == "car") a.type = ObstacleType::Car;
  else if (t == "truck") a.type = ObstacleType::Truck;
  else if (t == "bicycle") a.type = ObstacleType::Bicycle;
  else if (t == "pedestrian") a.type = ObstacleType::Pedestrian;
  else if (t == "motorcycle") a.type = ObstacleType::Motorcycle;
  else if (t == "bus") a.type = ObstacleType::Bus;
  else throw UsageError("--add-agent: unknown type '" + t + "' (car, truck, bus, bicycle, motorcycle, pedestrian)");
  auto num = [&](std::size_t i) {
    try {
      std::size_t pos = 0;
      const double v = std::stod(f[i], &pos);
      if (pos != f[i].size() || !std::isfinite(v)) throw std::invalid_argument("");
      return v;
    } catch (const std::exception&) {
      throw UsageError("--add-agent: field " + std::to_string(i + 1) + " must be a number, got '" + f[i] + "'");
    }
  };
  a.position = Vec2(num(1), num(2));
  a.velocity_mps = num(3);
  const double step = num(4);
  if (step < 0 || step != std::floor(step)) throw UsageError("--add-agent: step must be a whole number >= 0");
  a.step = static_cast<int>(step);
  if (f.size() == 6) a.orientation_rad = num(5);
  return a;
}

}  // namespace umbra::cli
