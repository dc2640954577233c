#include "umbra/config_yaml.hpp"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <vector>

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

// The shortest text that reads back as the same double (round-trips through --config exactly).
std::string shortest(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

template <class T>
Field field(const char* key, const char* doc, T EngineConfig::*m) {
  return {key, doc,
          [m](const EngineConfig& c) {
            std::ostringstream os;
            os.precision(17);  // round-trips through --config exactly
            if constexpr (std::is_same_v<T, bool>) os << (c.*m ? "true" : "false");
            else if constexpr (std::is_floating_point_v<T>) os << shortest(c.*m);
            else os << c.*m;
            return os.str();
          },
          [m](EngineConfig& c, const YAML::Node& n) { c.*m = n.as<T>(); }};
}

// A field anywhere inside EngineConfig: `ref` maps a config to the member.
template <class T, class Ref>
Field field_at(const char* key, const char* doc, Ref ref) {
  return {key, doc,
          [ref](const EngineConfig& c) {
            std::ostringstream os;
            os.precision(17);
            const T& v = ref(const_cast<EngineConfig&>(c));
            if constexpr (std::is_same_v<T, bool>) {
              os << (v ? "true" : "false");
            } else if constexpr (std::is_same_v<T, std::vector<double>>) {
              os << "[";
              for (std::size_t i = 0; i < v.size(); ++i) os << (i ? ", " : "") << shortest(v[i]);
              os << "]";
            } else if constexpr (std::is_floating_point_v<T>) {
              os << shortest(v);
            } else {
              os << v;
            }
            return os.str();
          },
          [ref](EngineConfig& c, const YAML::Node& n) { ref(c) = n.as<T>(); }};
}

// The sensors list as one flow sequence, so every key stays on one line.
std::string sensors_text(const EngineConfig& c) {
  std::string out = "[";
  for (std::size_t i = 0; i < c.sensors.size(); ++i) {
    const SensorMount& m = c.sensors[i];
    out += (i ? ", " : "") + std::string("{x_m: ") + shortest(m.x_m) + ", y_m: " + shortest(m.y_m) +
           ", yaw_rad: " + shortest(m.yaw_rad) + ", range_m: " + shortest(m.range_m) +
           ", fov_deg: " + shortest(m.fov_deg) + "}";
  }
  return out + "]";
}

// One item of `sensors:`: a mapping of the SensorMount keys (omitted ones
// keep SensorMount's defaults), checked with its line.
SensorMount read_sensor(const YAML::Node& n, const std::string& path) {
  const int line = n.Mark().line + 1;
  if (!n.IsMap()) throw InputError(path, line, "a sensor must be a mapping {x_m, y_m, yaw_rad, range_m, fov_deg}");
  SensorMount m;
  for (auto it = n.begin(); it != n.end(); ++it) {
    const int kl = it->first.Mark().line + 1;
    const std::string key = it->first.IsScalar() ? it->first.as<std::string>() : "";
    double* dst = key == "x_m"       ? &m.x_m
                  : key == "y_m"     ? &m.y_m
                  : key == "yaw_rad" ? &m.yaw_rad
                  : key == "range_m" ? &m.range_m
                  : key == "fov_deg" ? &m.fov_deg
                                     : nullptr;
    if (!dst) throw InputError(path, kl, "unknown sensor key '" + key + "' (x_m, y_m, yaw_rad, range_m, fov_deg)");
    try {
      *dst = it->second.as<double>();
    } catch (const YAML::Exception&) {
      throw InputError(path, kl, "bad value for sensor key '" + key + "'");
    }
  }
  check_sensor_mount(m, path, line);
  return m;
}

static_assert(kMaxSensors == 8, "the sensors field's doc says at most 8");

// `sensors:`: a sequence (empty or null: the single default sensor) of at
// most kMaxSensors mappings.
std::vector<SensorMount> read_sensors(const YAML::Node& n, const std::string& path) {
  const int line = n.Mark().line + 1;
  if (n.IsNull()) return {};
  if (!n.IsSequence()) throw InputError(path, line, "sensors must be a list of {x_m, y_m, yaw_rad, range_m, fov_deg}");
  if (n.size() > kMaxSensors)
    throw InputError(path, line,
                     "at most " + std::to_string(kMaxSensors) + " sensors, not " + std::to_string(n.size()));
  std::vector<SensorMount> out;
  for (const YAML::Node& item : n) out.push_back(read_sensor(item, path));
  return out;
}

#define UMBRA_SAFETY_FIELD(key, doc)     \
  field_at<decltype(SafetyConfig::key)>( \
      #key, doc, [](EngineConfig & c) -> auto& { return c.safety.key; })
#define UMBRA_CLASS_FIELDS(cls, name)                                                     \
  field_at<double>(                                                                       \
      #cls "_length_m", name " phantom: body length (m)",                                 \
      [](EngineConfig & c) -> auto& { return c.safety.cls.length_m; }),                   \
      field_at<double>(                                                                   \
          #cls "_width_m", name " phantom: body width (m)",                               \
          [](EngineConfig & c) -> auto& { return c.safety.cls.width_m; }),                \
      field_at<double>(                                                                   \
          #cls "_speed_mps", name " phantom: initial speed (m/s)",                        \
          [](EngineConfig & c) -> auto& { return c.safety.cls.speed_mps; }),              \
      field_at<double>(                                                                   \
          #cls "_fit_length_m", name " phantom: occluded rectangle it needs, length (m)", \
          [](EngineConfig & c) -> auto& { return c.safety.cls.fit_length_m; }),           \
      field_at<double>(                                                                   \
          #cls "_fit_width_m", name " phantom: occluded rectangle it needs, width (m)",   \
          [](EngineConfig & c) -> auto& { return c.safety.cls.fit_width_m; }),            \
      field_at<double>(                                                                   \
          #cls "_min_area_m2", name " phantom: smallest occluded region (m2)",            \
          [](EngineConfig & c) -> auto& { return c.safety.cls.min_area_m2; })

// The engine's and the polygon variant's parameters, in the order `umbra
// config` prints them.
std::vector<Field> engine_fields() {
  return {
      field("profile", "the preset the other values start from: paper (the reference's semantics) or strict",
            &EngineConfig::profile),
      field("cadence_steps", "the whole module and replanning run every K steps (1: every step; 3: the published code)",
            &EngineConfig::cadence_steps),
      field("resolution_m", "lane grid cell size (m)", &EngineConfig::resolution_m),
      field("sensor_range_m", "sensor disc radius (m)", &EngineConfig::sensor_range_m),
      field("sensor_fov_deg", "field of view around the ego heading (deg); 360 = all around",
            &EngineConfig::sensor_fov_deg),
      {"sensors",
       "several sensors: [{x_m, y_m (mount in the ego frame: x forward, y left, m), yaw_rad (to the ego heading), "
       "range_m, fov_deg}, ...], at most 8; [] = one sensor at the ego position with sensor_range_m and "
       "sensor_fov_deg, which a non-empty list replaces",
       sensors_text, [](EngineConfig&, const YAML::Node&) {}},  // read by read_sensors, with lines
      field("sensor_height_m", "sensor height for OctoMap occluders (m)", &EngineConfig::sensor_height_m),
      field("occluder_band_m", "OctoMap voxels within +- this of the sensor height occlude (m)",
            &EngineConfig::occluder_band_m),
      field("bicycles_occlude", "whether bicycles block the view", &EngineConfig::bicycles_occlude),
      field("tracking", "occlusion tracking (false: occluded = not visible now)", &EngineConfig::tracking),
      field("update_every", "tracking update every K steps, dt = K * scenario dt", &EngineConfig::update_every),
      field("tracking_model",
            "disc: the paper's round growth of v * dt within lanelets, through joins; along_s: fronts along s only",
            &EngineConfig::tracking_model),
      field("inflow", "entries of lanelets without predecessor are hidden again each step unless seen",
            &EngineConfig::inflow),
      field("min_area_m2", "after each update drop occluded pieces of at most this area (m2); 0 keeps all (the paper)",
            &EngineConfig::min_area_m2),
      field("reinit", "empty tracked set restarts from not visible: lanelet (paper), global (published code), none",
            &EngineConfig::reinit),
      field("speed_urban_mps", "propagation speed on urban lanelets (m/s)", &EngineConfig::speed_urban_mps),
      field("speed_sidewalk_mps", "on sidewalks and crosswalks, both directions (m/s)",
            &EngineConfig::speed_sidewalk_mps),
      field("speed_country_mps", "on country roads (m/s)", &EngineConfig::speed_country_mps),
      field("speed_highway_mps", "on highways and interstates (m/s)", &EngineConfig::speed_highway_mps),
      field("speed_other_mps", "on lanelets of any other type (m/s)", &EngineConfig::speed_other_mps),
      field("speed_from_limit", "use a lanelet's speed limit where it has one", &EngineConfig::speed_from_limit),
      field("lateral_speed_mps", "along_s model: spread across the lane (m/s)", &EngineConfig::lateral_speed_mps),
      field("max_cells", "budget: most lane grid cells a scenario may need", &EngineConfig::max_cells),
      field("max_columns", "budget: most cells across one lane", &EngineConfig::max_columns),
      field("threads", "worker threads, 0 = all cores", &EngineConfig::threads),
      field("polygon_road_buffer_m", "polygon variant: obstacles are visible within this of the road (m)",
            &EngineConfig::polygon_road_buffer_m),
      field("polygon_min_area_m2", "polygon variant: tracked occluded pieces of at most this area are dropped (m2)",
            &EngineConfig::polygon_min_area_m2),
      field("polygon_chain_length_m", "polygon variant: lane chains merge successors until at least this long (m)",
            &EngineConfig::polygon_chain_length_m),
      field("polygon_sensor_vertices", "polygon variant: vertices of the sensor disc polygon",
            &EngineConfig::polygon_sensor_vertices),
      field("polygon_circle_vertices", "polygon variant: vertices of an obstacle circle's polygon",
            &EngineConfig::polygon_circle_vertices),
      field("polygon_buffer_quadrant_segments", "polygon variant: segments per quarter circle of the tracking buffer",
            &EngineConfig::polygon_buffer_quadrant_segments),
      field("polygon_max_chains", "polygon variant budget: most lane chains a road network may have",
            &EngineConfig::polygon_max_chains),
  };
}

// The safety module's parameters (SafetyConfig), after the engine's.
std::vector<Field> safety_fields() {
  return {
      UMBRA_SAFETY_FIELD(aoi_time_s,
                         "area of interest: length along the path = max(this * ego speed, aoi_min_length_m) (s)"),
      UMBRA_SAFETY_FIELD(aoi_min_length_m, "area of interest: shortest length along the path (m)"),
      UMBRA_SAFETY_FIELD(aoi_half_width_m, "area of interest: distance from the path (m)"),
      UMBRA_SAFETY_FIELD(min_occluded_area_m2, "occluded regions smaller than this spawn no phantom (m2)"),
      UMBRA_SAFETY_FIELD(route_depth, "successors followed from a phantom's lanelet to the path (0..2)"),
      UMBRA_SAFETY_FIELD(vehicle_search_begin_m,
                         "vehicle phantoms: search area starts this far ahead along the path (m)"),
      UMBRA_SAFETY_FIELD(vehicle_search_end_m, "vehicle phantoms: search area ends this far ahead along the path (m)"),
      UMBRA_SAFETY_FIELD(vehicle_point_min_ahead_m, "vehicle phantoms: spawn points at least this far ahead (m)"),
      UMBRA_SAFETY_FIELD(phantoms_on_route, "vehicle phantoms on the ego's own route lanes too"),
      UMBRA_SAFETY_FIELD(vehicle_fit,
                         "partial: fit rectangle overlaps >= the class's min_area_m2 of occluded cells; whole: all"),
      UMBRA_SAFETY_FIELD(vehicle_order,
                         "nearest: skeleton points nearest the ego first, nearest kept; front: region fronts, soonest"),
      UMBRA_SAFETY_FIELD(max_pedestrians, "most pedestrian phantoms"),
      UMBRA_SAFETY_FIELD(max_vehicles, "most vehicle phantoms (cars, bicycles, trucks together)"),
      UMBRA_SAFETY_FIELD(spawn_cars, "spawn car phantoms"),
      UMBRA_SAFETY_FIELD(spawn_bicycles, "spawn bicycle phantoms"),
      UMBRA_SAFETY_FIELD(spawn_trucks, "spawn truck phantoms"),
      UMBRA_CLASS_FIELDS(car, "car"),
      UMBRA_CLASS_FIELDS(bicycle, "bicycle"),
      UMBRA_CLASS_FIELDS(truck, "truck"),
      UMBRA_SAFETY_FIELD(pedestrian_speed_mps, "pedestrian phantom speed toward the path (m/s)"),
      UMBRA_SAFETY_FIELD(pedestrian_length_m, "pedestrian body depth (m)"),
      UMBRA_SAFETY_FIELD(pedestrian_width_m, "pedestrian body width (m)"),
      UMBRA_SAFETY_FIELD(pedestrian_obstacle_range_m,
                         "pedestrians behind visible static obstacles this close to the ego (m)"),
      UMBRA_SAFETY_FIELD(pedestrian_offset_m,
                         "pedestrian spawn point this far past the obstacle's silhouette corner (m)"),
      UMBRA_SAFETY_FIELD(pedestrians_on_walkable, "pedestrian phantoms in occluded cells of walkable lanelets"),
      UMBRA_SAFETY_FIELD(pedestrians_behind_buildings, "pedestrian phantoms behind buildings too"),
      UMBRA_SAFETY_FIELD(pedestrians_behind_turns, "pedestrian phantoms on the inner side of the path's turns"),
      UMBRA_SAFETY_FIELD(turn_min_angle_rad, "a turn: the path's heading changes at least this (rad)"),
      UMBRA_SAFETY_FIELD(turn_window_m, "... over this length of path (m)"),
      UMBRA_SAFETY_FIELD(turn_probe_m, "turn pedestrians stand at most this far from the path (m)"),
      UMBRA_SAFETY_FIELD(horizon_s, "prediction horizon (s)"),
      UMBRA_SAFETY_FIELD(end_speed_factors, "vehicle phantom profiles: end speed = factor * initial speed"),
      UMBRA_SAFETY_FIELD(max_predictions_per_agent, "most predictions per phantom (paths x profiles)"),
      UMBRA_SAFETY_FIELD(prediction_length_scale, "phantom prediction shape: body length times this"),
      UMBRA_SAFETY_FIELD(prediction_width_scale, "phantom prediction shape: body width times this (car mass from it)"),
      UMBRA_SAFETY_FIELD(variance0_m2, "prediction position variance at step 0 (m2)"),
      UMBRA_SAFETY_FIELD(variance_growth_per_step, "variance factor per prediction step"),
      UMBRA_SAFETY_FIELD(track_timeout_s, "obstacles out of sight are predicted this long (s)"),
      UMBRA_SAFETY_FIELD(max_tracked, "most obstacles tracked out of sight"),
      UMBRA_SAFETY_FIELD(drop_tracks_in_view,
                         "drop a tracked obstacle once a sensor sees every place it could have reached (false: keep it "
                         "track_timeout_s, as the reference)"),
      UMBRA_SAFETY_FIELD(track_reach_accel_mps2,
                         "drop_tracks_in_view: places reached at the last speed plus this acceleration (m/s2)"),
      UMBRA_SAFETY_FIELD(ego_length_m, "ego length (m)"),
      UMBRA_SAFETY_FIELD(ego_width_m, "ego width (m)"),
      UMBRA_SAFETY_FIELD(margin_length_m, "added to the ego length for the collision box (m)"),
      UMBRA_SAFETY_FIELD(margin_width_m, "added to the ego width for the collision box (m)"),
      UMBRA_SAFETY_FIELD(ego_mass_kg, "ego mass (kg)"),
      UMBRA_SAFETY_FIELD(max_distance_m, "agents farther than this from the ego centre: probability 0 (m)"),
      UMBRA_SAFETY_FIELD(r_max, "reject a trajectory whose max risk exceeds this"),
      UMBRA_SAFETY_FIELD(harm_max, "or whose harm at some prediction's most probable step exceeds this"),
      UMBRA_SAFETY_FIELD(harm_probability_min, "that harm counts when the probability exceeds this"),
      UMBRA_SAFETY_FIELD(harm_parties, "whose harm counts: phantom (the other party) or both (the larger)"),
      UMBRA_SAFETY_FIELD(fallback,
                         "nothing passes: lowest end speed among feasible (collisions aside) or collision_free ones"),
      UMBRA_SAFETY_FIELD(pedestrian_mass_kg, "pedestrian mass (kg)"),
      UMBRA_SAFETY_FIELD(bicycle_mass_kg, "bicycle and rider mass (kg)"),
      UMBRA_SAFETY_FIELD(motorcycle_mass_kg, "motorcycle mass (kg)"),
      UMBRA_SAFETY_FIELD(bus_mass_kg, "bus mass (kg)"),
      UMBRA_SAFETY_FIELD(truck_mass_kg, "truck mass (kg)"),
      UMBRA_SAFETY_FIELD(max_trajectories, "budget: most trajectories one assess() call takes"),
  };
}

const std::vector<Field>& fields() {
  static const std::vector<Field> f = [] {
    std::vector<Field> all = engine_fields();
    for (Field& x : safety_fields()) all.push_back(std::move(x));
    return all;
  }();
  return f;
}

}  // namespace

// Where each setting that tells the profiles apart takes effect.
static const char* used_in(const std::string& key) {
  static const std::map<std::string, const char*> where = {
      {"profile", "engine/base/src/config.cpp (profile_config)"},
      {"harm_parties", "kernels/src/risk.cpp (harm_of)"},
      {"vehicle_fit", "engine/safety/src/phantom_vehicles.cpp"},
      {"vehicle_order", "engine/safety/src/phantom_vehicles.cpp"},
      {"vehicle_search_begin_m", "engine/safety/src/phantom_vehicles.cpp"},
      {"vehicle_point_min_ahead_m", "engine/safety/src/phantom_vehicles.cpp"},
      {"pedestrians_on_walkable", "engine/safety/src/phantom_pedestrians.cpp"},
      {"pedestrians_behind_buildings", "engine/safety/src/phantom_pedestrians.cpp"},
      {"fallback", "engine/planning/src/closed_loop.cpp (select_candidate)"},
  };
  const auto it = where.find(key);
  return it == where.end() ? "engine/base/include/umbra/config.hpp" : it->second;
}

std::string profiles_markdown() {
  const EngineConfig paper = profile_config("paper"), strict = profile_config("strict");
  std::ostringstream os;
  os << "| parameter | paper | strict | meaning | where |\n|---|---|---|---|---|\n";
  for (const Field& f : fields()) {
    const std::string a = f.get(paper), b = f.get(strict);
    if (a == b) continue;
    os << "| `" << f.key << "` | " << a << " | " << b << " | " << f.doc << " | `" << used_in(f.key) << "` |\n";
  }
  return os.str();
}

std::string config_to_yaml(const EngineConfig& c) {
  std::ostringstream os;
  os << "# umbra engine configuration: every parameter, its default and unit.\n";
  for (const Field& f : fields()) os << f.key << ": " << f.get(c) << "  # " << f.doc << "\n";
  return os.str();
}

namespace {
// A configuration is a few hundred bytes; anything far larger is not one (and
// must not be read whole into memory).
constexpr std::size_t kMaxConfigBytes = 1u << 20;

// The profile named by the mapping's `profile` key, else `base`.
EngineConfig base_of(const YAML::Node& root, const std::string& path, const std::string& base) {
  std::string name = base;
  if (const YAML::Node p = root["profile"]) {
    try {
      name = p.as<std::string>();
    } catch (const YAML::Exception&) {
      throw InputError(path, p.Mark().line + 1, "bad value for 'profile'");
    }
  }
  try {
    return profile_config(name);
  } catch (const std::invalid_argument& e) {
    throw InputError(path, root["profile"] ? root["profile"].Mark().line + 1 : 0, e.what());
  }
}
}  // namespace

EngineConfig config_from_yaml_string(const std::string& text, const std::string& path, const std::string& profile) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(path, e.mark.line + 1, "malformed YAML: " + e.msg);
  }
  if (root.IsNull()) return profile_config_or_input_error(profile, path);
  if (!root.IsMap()) throw InputError(path, root.Mark().line + 1, "the configuration must be a mapping of key: value");
  EngineConfig c = base_of(root, path, profile);
  for (auto it = root.begin(); it != root.end(); ++it) {
    const int line = it->first.Mark().line + 1;
    if (!it->first.IsScalar()) throw InputError(path, line, "a parameter name must be a plain word");
    const std::string key = it->first.as<std::string>();
    const Field* f = nullptr;
    for (const Field& x : fields())
      if (key == x.key) f = &x;
    if (!f) throw InputError(path, line, "unknown parameter '" + key + "' (umbra config lists them)");
    if (key == "sensors") {  // checked item by item, with their lines
      c.sensors = read_sensors(it->second, path);
      continue;
    }
    try {
      f->set(c, it->second);
    } catch (const YAML::Exception&) {
      throw InputError(path, line, "bad value for '" + key + "'");
    }
  }
  check_config(c, path);
  return c;
}

EngineConfig profile_config_or_input_error(const std::string& profile, const std::string& path) {
  try {
    return profile_config(profile);
  } catch (const std::invalid_argument& e) {
    throw InputError(path, 0, e.what());
  }
}

EngineConfig config_from_yaml_file(const std::string& path, const std::string& profile) {
  // Read whole first (bounded), so a file that changes while read is parsed
  // as whatever was read, and YAML errors keep their line numbers.
  // Only regular files: a FIFO would block in open() until a writer comes.
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (!ec && std::filesystem::exists(st) && !std::filesystem::is_regular_file(st))
    throw InputError(path, 0, "cannot open configuration file: not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "cannot open configuration file");
  std::string text;
  char buf[4096];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    text.append(buf, static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMaxConfigBytes)
      throw InputError(path, 0, "configuration file is larger than " + std::to_string(kMaxConfigBytes) + " bytes");
  }
  if (in.bad()) throw InputError(path, 0, "cannot read configuration file");
  return config_from_yaml_string(text, path, profile);
}

}  // namespace umbra
