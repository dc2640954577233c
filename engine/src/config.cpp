#include "umbra/config.hpp"

#include <cmath>
#include <functional>
#include <map>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "umbra/error.hpp"

namespace umbra {
namespace {

struct Field {
  const char* key;
  const char* doc;
  std::function<std::string(const EngineConfig&)> get;
  std::function<void(EngineConfig&, const YAML::Node&)> set;
};

template <class T>
Field field(const char* key, const char* doc, T EngineConfig::*m) {
  return {key, doc,
          [m](const EngineConfig& c) {
            std::ostringstream os;
            os.precision(17);  // round-trips through --config exactly
            if constexpr (std::is_same_v<T, bool>) os << (c.*m ? "true" : "false");
            else os << c.*m;
            return os.str();
          },
          [m](EngineConfig& c, const YAML::Node& n) { c.*m = n.as<T>(); }};
}

const std::vector<Field>& fields() {
  static const std::vector<Field> f = {
      field("resolution_m", "lane grid cell size (m)", &EngineConfig::resolution_m),
      field("sensor_range_m", "sensor disc radius (m)", &EngineConfig::sensor_range_m),
      field("sensor_fov_deg", "field of view around the ego heading (deg); 360 = all around", &EngineConfig::sensor_fov_deg),
      field("sensor_height_m", "sensor height for OctoMap occluders (m)", &EngineConfig::sensor_height_m),
      field("occluder_band_m", "OctoMap voxels within +- this of the sensor height occlude (m)", &EngineConfig::occluder_band_m),
      field("bicycles_occlude", "whether bicycles block the view", &EngineConfig::bicycles_occlude),
      field("tracking", "occlusion tracking (false: occluded = not visible now)", &EngineConfig::tracking),
      field("update_every", "tracking update every K steps, dt = K * scenario dt", &EngineConfig::update_every),
      field("speed_urban_mps", "propagation speed on urban lanelets (m/s)", &EngineConfig::speed_urban_mps),
      field("speed_sidewalk_mps", "on sidewalks and crosswalks, both directions (m/s)", &EngineConfig::speed_sidewalk_mps),
      field("speed_country_mps", "on country roads (m/s)", &EngineConfig::speed_country_mps),
      field("speed_highway_mps", "on highways and interstates (m/s)", &EngineConfig::speed_highway_mps),
      field("speed_other_mps", "on lanelets of any other type (m/s)", &EngineConfig::speed_other_mps),
      field("speed_from_limit", "use a lanelet's speed limit where it has one", &EngineConfig::speed_from_limit),
      field("lateral_speed_mps", "spread across the lane (m/s)", &EngineConfig::lateral_speed_mps),
      field("max_cells", "budget: most lane grid cells a scenario may need", &EngineConfig::max_cells),
      field("max_columns", "budget: most cells across one lane", &EngineConfig::max_columns),
      field("threads", "worker threads, 0 = all cores", &EngineConfig::threads),
  };
  return f;
}

}  // namespace

std::string config_to_yaml(const EngineConfig& c) {
  std::ostringstream os;
  os << "# umbra engine configuration: every parameter, its default and unit.\n";
  for (const Field& f : fields()) os << f.key << ": " << f.get(c) << "  # " << f.doc << "\n";
  return os.str();
}

EngineConfig config_from_yaml_file(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw InputError(path, 0, "cannot open configuration file");
  } catch (const YAML::Exception& e) {
    throw InputError(path, e.mark.line + 1, "malformed YAML: " + e.msg);
  }
  EngineConfig c;
  if (root.IsNull()) return c;
  if (!root.IsMap()) throw InputError(path, root.Mark().line + 1, "the configuration must be a mapping of key: value");
  for (auto it = root.begin(); it != root.end(); ++it) {
    const std::string key = it->first.as<std::string>();
    const int line = it->first.Mark().line + 1;
    const Field* f = nullptr;
    for (const Field& x : fields())
      if (key == x.key) f = &x;
    if (!f) throw InputError(path, line, "unknown parameter '" + key + "' (umbra config lists them)");
    try {
      f->set(c, it->second);
    } catch (const YAML::Exception&) {
      throw InputError(path, line, "bad value for '" + key + "'");
    }
  }
  auto positive = [&](double v, const char* k) {
    if (!(v > 0) || !std::isfinite(v)) throw InputError(path, 0, std::string(k) + " must be a positive number");
  };
  positive(c.resolution_m, "resolution_m");
  positive(c.sensor_range_m, "sensor_range_m");
  if (c.sensor_fov_deg <= 0 || c.sensor_fov_deg > 360) throw InputError(path, 0, "sensor_fov_deg must be in (0, 360]");
  if (c.update_every < 1) throw InputError(path, 0, "update_every must be at least 1");
  for (double v : {c.speed_urban_mps, c.speed_sidewalk_mps, c.speed_country_mps, c.speed_highway_mps,
                   c.speed_other_mps, c.lateral_speed_mps})
    if (v < 0 || !std::isfinite(v)) throw InputError(path, 0, "speeds must be finite and not negative");
  return c;
}

}  // namespace umbra
