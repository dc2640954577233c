// Lanelet2 reader: what the tags mean (docs/inputs.md has the tables). The
// defaults are Lanelet2's: a lanelet without subtype is a road, without
// location urban, without one_way one-directional; pedestrians walk lanelets
// in both directions.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <map>

#include "lanelet2_internal.hpp"

namespace umbra::l2 {
namespace {

constexpr double kKmhToMps = 1.0 / 3.6;
constexpr double kMphToMps = 0.44704;  // international mile per hour, exact
// German sign 274.1 starts a "Tempo 30" zone: 30 km/h.
constexpr double kZone30Kmh = 30.0;

std::string lower(std::string_view s) {
  std::string o(s);
  for (char& c : o) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return o;
}

struct SubtypeMeaning {
  LaneletType type;
  bool pedestrian;
  const char* users;  // default participants, CommonRoad's user names
};

const std::map<std::string, SubtypeMeaning>& subtypes() {
  static const std::map<std::string, SubtypeMeaning> k = {
      {"road", {LaneletType::Urban, false, "vehicle"}},
      {"highway", {LaneletType::Highway, false, "vehicle"}},
      {"play_street", {LaneletType::Urban, false, "vehicle"}},
      {"emergency_lane", {LaneletType::Shoulder, false, "priorityVehicle"}},
      {"road_shoulder", {LaneletType::Shoulder, false, "vehicle"}},
      {"bus_lane", {LaneletType::BusLane, false, "bus"}},
      {"bicycle_lane", {LaneletType::BicycleLane, false, "bicycle"}},
      {"exit", {LaneletType::DriveWay, false, "vehicle"}},
      {"walkway", {LaneletType::Sidewalk, true, "pedestrian"}},
      {"crosswalk", {LaneletType::Crosswalk, true, "pedestrian"}},
      {"stairs", {LaneletType::Sidewalk, true, "pedestrian"}},
  };
  return k;
}

// participant:vehicle:car=yes -> "car"; CommonRoad's user names.
std::string user_name(std::string_view participant) {
  static const std::map<std::string, std::string> k = {
      {"vehicle", "vehicle"},   {"vehicle:car", "car"},         {"vehicle:bus", "bus"},
      {"vehicle:taxi", "taxi"}, {"vehicle:truck", "truck"},     {"vehicle:motorcycle", "motorcycle"},
      {"bicycle", "bicycle"},   {"pedestrian", "pedestrian"},   {"vehicle:emergency", "priorityVehicle"},
      {"train", "train"},       {"vehicle:car:electric", "car"}};
  auto it = k.find(std::string(participant));
  return it == k.end() ? "" : it->second;
}

bool yes(std::string_view v) { return v == "yes" || v == "true" || v == "1"; }
bool no(std::string_view v) { return v == "no" || v == "false" || v == "0"; }

LaneletType type_of(std::string_view subtype, const SubtypeMeaning* m, std::string_view location) {
  if (!m) return LaneletType::Unknown;
  if (m->type == LaneletType::Urban && subtype == "road" && location == "nonurban") return LaneletType::Country;
  return m->type;
}

void read_participants(const OsmRelation& r, LaneletTagging& t, Context& cx) {
  std::vector<std::string> given;
  bool any = false;
  for (const auto& [k, v] : r.tags) {
    if (!k.starts_with("participant:")) continue;
    any = true;
    const std::string u = user_name(std::string_view(k).substr(12));
    if (u.empty()) {
      cx.warn(r.offset, "lanelet " + std::to_string(r.id) + ": unknown " + k + " ignored");
    } else if (yes(lower(v))) {
      given.push_back(u);
    }
  }
  if (any) t.users = std::move(given);
}

}  // namespace

LaneletTagging lanelet_tagging(const OsmRelation& r, Context& cx) {
  LaneletTagging t;
  const std::string who = "lanelet " + std::to_string(r.id);
  std::string subtype = lower(tag(r.tags, "subtype"));
  if (subtype.empty()) {
    cx.warn(r.offset, who + ": no subtype; read as road (Lanelet2's default)");
    subtype = "road";
  }
  auto it = subtypes().find(subtype);
  const SubtypeMeaning* m = it == subtypes().end() ? nullptr : &it->second;
  if (!m) cx.warn(r.offset, who + ": subtype \"" + subtype + "\" has no umbra lanelet type; read as unknown");
  t.type = type_of(subtype, m, lower(tag(r.tags, "location")));
  t.pedestrian = m && m->pedestrian;
  if (m) t.users = {m->users};
  read_participants(r, t, cx);
  const std::string ow = lower(tag(r.tags, "one_way"));
  if (no(ow)) t.one_way = false;
  else if (!ow.empty() && !yes(ow)) cx.warn(r.offset, who + ": one_way \"" + ow + "\" read as yes");
  // Pedestrians may walk any lanelet both ways (Lanelet2's pedestrian rules).
  if (t.pedestrian) t.one_way = false;
  return t;
}

LineMarking line_marking(const OsmWay& w, Context& cx) {
  const std::string type = lower(tag(w.tags, "type"));
  const std::string sub = lower(tag(w.tags, "subtype"));
  if (type == "line_thin" || type == "line_thick") {
    const bool thick = type == "line_thick";
    // solid_dashed / dashed_solid: solid on one side, so crossing is not
    // free from both; read as solid.
    if (sub == "solid" || sub == "solid_solid" || sub == "solid_dashed" || sub == "dashed_solid")
      return thick ? LineMarking::BroadSolid : LineMarking::Solid;
    if (sub == "dashed") return thick ? LineMarking::BroadDashed : LineMarking::Dashed;
    cx.warn(w.offset, sub.empty() ? type + " without subtype read as unknown marking"
                                  : type + " with subtype \"" + sub + "\" read as unknown marking");
    return LineMarking::Unknown;
  }
  static const char* kUnpainted[] = {"curbstone",  "road_border",        "virtual",       "wall",    "fence",
                                     "guard_rail", "pedestrian_marking", "zebra_marking", "keepout", "rail"};
  for (const char* u : kUnpainted)
    if (type == u) return LineMarking::NoMarking;
  if (type.empty()) cx.warn(w.offset, "bound way without type read as unknown marking");
  else cx.warn(w.offset, "bound way type \"" + type + "\" read as unknown marking");
  return LineMarking::Unknown;
}

std::optional<double> parse_speed_mps(std::string_view v) {
  while (!v.empty() && std::isspace(static_cast<unsigned char>(v.front()))) v.remove_prefix(1);
  double x = 0.0;
  auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
  if (ec != std::errc() || !std::isfinite(x) || x <= 0.0) return std::nullopt;
  std::string unit;
  for (const char* c = p; c != v.data() + v.size(); ++c)
    if (!std::isspace(static_cast<unsigned char>(*c))) unit += static_cast<char>(std::tolower(*c));
  if (unit.empty() || unit == "km/h" || unit == "kmh" || unit == "kph") return x * kKmhToMps;
  if (unit == "mph") return x * kMphToMps;
  if (unit == "m/s" || unit == "mps") return x;
  return std::nullopt;
}

namespace {
// German speed signs: de274 followed by the speed ("de274-60", "de274_60"),
// or de274.1 / de274_1 (Tempo 30 zone).
std::optional<double> sign_speed_mps(std::string s) {
  s = lower(s);
  if (!s.starts_with("de274")) return std::nullopt;
  std::string_view rest = std::string_view(s).substr(5);
  if (!rest.empty() && (rest.front() == '-' || rest.front() == '_' || rest.front() == '.')) rest.remove_prefix(1);
  if (rest == "1") return kZone30Kmh * kKmhToMps;
  if (rest.empty() || rest == "2") return std::nullopt;  // no speed, or the zone's end
  return parse_speed_mps(rest);
}
}  // namespace

std::optional<double> speed_limit_element_mps(const OsmRelation& r, const OsmData& osm) {
  if (auto v = parse_speed_mps(tag(r.tags, "speed_limit"))) return v;
  if (auto v = sign_speed_mps(std::string(tag(r.tags, "sign_type")))) return v;
  for (const OsmMember& m : r.members) {
    if (m.role != "refers" || m.type != "way") continue;
    auto w = osm.ways.find(m.ref);
    if (w == osm.ways.end()) continue;
    if (auto v = sign_speed_mps(std::string(tag(w->second.tags, "subtype")))) return v;
  }
  return std::nullopt;
}

bool is_occluder_way(const Tags& tags) {
  const std::string type = lower(tag(tags, "type"));
  if (type == "wall" || type == "fence" || type == "building" || type == "obstacle") return true;
  return is_occluder_area(tags);
}

bool is_occluder_area(const Tags& tags) {
  if (lower(tag(tags, "subtype")) == "building") return true;
  return has_tag(tags, "building") && !no(lower(tag(tags, "building")));
}

}  // namespace umbra::l2
