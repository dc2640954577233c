#include "options.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>

#include "umbra/config_yaml.hpp"

namespace umbra::cli {

OptionSet::OptionSet(const std::string& command) : app_("umbra " + command), command_(command) {
  app_.set_help_flag("-h,--help");
}

void OptionSet::add_profile_and_config(EngineConfig& cfg, std::string* config_file) {
  cfg = profile_config(profile_);
  app_.add_option_function<std::string>("--profile", [this, &cfg](const std::string& p) {
    if (std::find(std::begin(kProfiles), std::end(kProfiles), p) == std::end(kProfiles))
      throw UsageError("--profile takes paper or strict, got '" + p + "'");
    profile_ = p;
    cfg = profile_config(p);
  });
  app_.add_option_function<std::string>("--config", [this, &cfg, config_file](const std::string& f) {
    if (config_file) *config_file = f;
    cfg = config_from_yaml_file(f, profile_);
  });
}

void OptionSet::parse(const Args& args) {
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes them last first
  try {
    app_.parse(reversed);
  } catch (const CLI::CallForHelp&) {
    throw HelpRequested();
  } catch (const CLI::ParseError& e) {
    std::string what = e.what();
    if (what.size() > 1 && std::islower(static_cast<unsigned char>(what[1])))  // "The ...", not "FILE ..."
      what[0] = static_cast<char>(std::tolower(static_cast<unsigned char>(what[0])));
    throw UsageError(what + "; see umbra " + command_ + " --help");
  }
}

void OutputOptions::add_to(CLI::App& app) {
  app.add_option("--out", out);
  app.add_flag("--frames", frames);
  app.add_flag("--report", report);
  app.add_option("--video", video);
}

void OutputOptions::check() {
  if ((frames || report || !video.empty()) && out.empty())
    throw UsageError("--frames, --report and --video need --out DIR");
  if (report || !video.empty()) frames = true;
}

namespace {

// The text as a double (the whole of it), or nullopt.
std::optional<double> to_double(const std::string& s) {
  if (s.empty() || std::isspace(static_cast<unsigned char>(s[0]))) return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const double d = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || std::isnan(d)) return std::nullopt;
  return d;
}

std::string fmt(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

}  // namespace

CLI::Validator whole_number(long long lo, long long hi) {
  const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return CLI::Validator(
      [lo, hi, range](std::string& s) -> std::string {
        char* end = nullptr;
        errno = 0;
        const long long v = s.empty() ? 0 : std::strtoll(s.c_str(), &end, 10);
        if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE || v < lo || v > hi)
          return "takes a whole number in " + range + ", got '" + s + "'";
        return {};
      },
      "");  // umbra prints its own help texts
}

CLI::Validator number_in(double lo, double hi, bool allow_inf) {
  const std::string range = "[" + fmt(lo) + ", " + fmt(hi) + "]" + (allow_inf ? " or inf" : "");
  return CLI::Validator(
      [lo, hi, allow_inf, range](std::string& s) -> std::string {
        const auto d = to_double(s);
        const bool ok = d && ((std::isfinite(*d) && *d >= lo && *d <= hi) || (allow_inf && *d == INFINITY));
        return ok ? std::string() : "takes a number in " + range + ", got '" + s + "'";
      },
      "");  // umbra prints its own help texts
}

CLI::Validator positive_number() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        const auto d = to_double(s);
        return d && std::isfinite(*d) && *d > 0 ? std::string() : "takes a positive number, got '" + s + "'";
      },
      "");  // umbra prints its own help texts
}

CLI::Option* add_on_off(CLI::App& app, const std::string& name, bool& b, const std::string& what) {
  return app
      .add_option_function<std::string>(
          name, [&b](const std::string& v) { b = v == "on"; }, what)
      ->check(CLI::Validator(
          [](std::string& s) -> std::string {
            return s == "on" || s == "off" ? "" : "takes on or off, got '" + s + "'";
          },
          "on|off"));
}

std::vector<std::string> mode_names() { return {"ours", "notrack", "baseline", "omniscient", "frenetix-occlusion"}; }

DriveMode parse_mode(const std::string& s) {
  if (s == "ours") return DriveMode::Ours;
  if (s == "notrack") return DriveMode::NoTrack;
  if (s == "baseline") return DriveMode::Baseline;
  if (s == "omniscient") return DriveMode::Omniscient;
  if (s == "frenetix-occlusion") return DriveMode::FrenetixOcclusion;
  throw UsageError("--mode takes ours, notrack, baseline, omniscient or frenetix-occlusion, got '" + s + "'");
}

void check_variant(const std::string& v) {
  if (v != "grid" && v != "polygon") throw UsageError("--variant takes grid or polygon, got '" + v + "'");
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
    const auto v = to_double(f[i]);
    if (!v || !std::isfinite(*v))
      throw UsageError("--add-agent: field " + std::to_string(i + 1) + " must be a number, got '" + f[i] + "'");
    return *v;
  };
  a.position = Vec2(num(1), num(2));
  a.velocity_mps = num(3);
  const double step = num(4);
  if (step < 0 || step != std::floor(step) || step > std::numeric_limits<int>::max())
    throw UsageError("--add-agent: step must be a whole number >= 0");
  a.step = static_cast<int>(step);
  if (f.size() == 6) a.orientation_rad = num(5);
  return a;
}

}  // namespace umbra::cli
