// Lanelet2 reader, step 1: the OSM primitives (nodes, ways, relations) as
// plain records, numbers checked, nothing interpreted yet.
#include <charconv>
#include <cmath>
#include <limits>

#include "lanelet2_internal.hpp"
#include "umbra/error.hpp"

namespace umbra::l2 {

std::string_view tag(const Tags& tags, std::string_view k) {
  for (const auto& [key, v] : tags)
    if (key == k) return v;
  return {};
}
bool has_tag(const Tags& tags, std::string_view k) {
  for (const auto& kv : tags)
    if (kv.first == k) return true;
  return false;
}

void Context::fail(std::ptrdiff_t offset, const std::string& what) const {
  throw InputError(name_, lines_.line_of(offset), what);
}
void Context::warn(std::ptrdiff_t offset, const std::string& what) {
  warnings_.push_back(InputError::format(name_, lines_.line_of(offset), what));
}

namespace {

std::string_view trimmed(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

double number(pugi::xml_node n, std::string_view text, const std::string& what, const Context& cx) {
  std::string_view s = trimmed(text);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  double v = 0.0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || p != s.data() + s.size() || !std::isfinite(v))
    cx.fail(n.offset_debug(), what + " \"" + std::string(trimmed(text)) + "\" is not a finite number");
  return v;
}

Id id_of(pugi::xml_node n, const char* attr, const Context& cx) {
  pugi::xml_attribute a = n.attribute(attr);
  if (!a) cx.fail(n.offset_debug(), "<" + std::string(n.name()) + "> has no " + attr + " attribute");
  std::string_view s = trimmed(a.value());
  Id v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || p != s.data() + s.size())
    cx.fail(n.offset_debug(), std::string(attr) + " \"" + std::string(s) + "\" is not an integer id");
  return v;
}

Tags tags_of(pugi::xml_node n) {
  Tags t;
  for (pugi::xml_node c : n.children("tag")) t.emplace_back(c.attribute("k").as_string(), c.attribute("v").as_string());
  return t;
}

// One angle in degrees within +-limit, or absent.
std::optional<double> angle(pugi::xml_node n, const char* attr, double limit, const Context& cx) {
  pugi::xml_attribute a = n.attribute(attr);
  if (!a) return std::nullopt;
  const double v = number(n, a.value(), attr, cx);
  if (std::abs(v) > limit)
    cx.fail(n.offset_debug(), std::string(attr) + " " + a.value() + " is beyond +-" + std::to_string(int(limit)) + "°");
  return v;
}

OsmNode node(pugi::xml_node n, const Context& cx) {
  OsmNode o;
  o.offset = n.offset_debug();
  o.lat_deg = angle(n, "lat", 90.0, cx);
  o.lon_deg = angle(n, "lon", 180.0, cx);
  std::optional<double> lx, ly;
  for (pugi::xml_node t : n.children("tag")) {
    const std::string_view k = t.attribute("k").as_string();
    if (k != "local_x" && k != "local_y") continue;
    const double v = number(t, t.attribute("v").as_string(), std::string(k), cx);
    if (std::abs(v) > cx.limits().max_abs_coordinate_m)
      cx.fail(t.offset_debug(), std::string(k) + " " + t.attribute("v").as_string() + " is absurd (beyond the limit)");
    (k == "local_x" ? lx : ly) = v;
  }
  if (lx && ly) o.local = Vec2(*lx, *ly);
  return o;
}

OsmWay way(pugi::xml_node n, const Context& cx) {
  OsmWay w;
  w.offset = n.offset_debug();
  for (pugi::xml_node nd : n.children("nd")) w.nodes.push_back(id_of(nd, "ref", cx));
  w.tags = tags_of(n);
  return w;
}

OsmRelation relation(pugi::xml_node n, Id id, const Context& cx) {
  OsmRelation r;
  r.id = id;
  r.offset = n.offset_debug();
  for (pugi::xml_node m : n.children("member"))
    r.members.push_back(
        {m.attribute("type").as_string(), m.attribute("role").as_string(), id_of(m, "ref", cx), m.offset_debug()});
  r.tags = tags_of(n);
  return r;
}

}  // namespace

OsmData parse_osm(const pugi::xml_document& doc, Context& cx) {
  pugi::xml_node root = doc.child("osm");
  if (!root) {
    pugi::xml_node first = doc.first_child();
    while (first && first.type() != pugi::node_element) first = first.next_sibling();
    cx.fail(first ? first.offset_debug() : 0,
            first ? "root element is <" + std::string(first.name()) + ">, expected <osm> (a Lanelet2 map)"
                  : "no <osm> root element");
  }
  OsmData osm;
  for (pugi::xml_node n : root.children()) {
    if (n.type() != pugi::node_element) continue;
    const std::string_view name = n.name();
    if (name != "node" && name != "way" && name != "relation") continue;  // bounds, MetaInfo, ...
    const Id id = id_of(n, "id", cx);
    // JOSM marks deleted primitives with action="delete"; they are not in the map.
    if (std::string_view(n.attribute("action").as_string()) == "delete") continue;
    bool fresh = true;
    if (name == "node") {
      fresh = osm.nodes.emplace(id, node(n, cx)).second;
      if (!osm.first_node) osm.first_node = id;
    } else if (name == "way") {
      fresh = osm.ways.emplace(id, way(n, cx)).second;
    } else {
      fresh = osm.relation_index.emplace(id, osm.relations.size()).second;
      if (fresh) osm.relations.push_back(relation(n, id, cx));
    }
    if (!fresh) cx.warn(n.offset_debug(), std::string(name) + " " + std::to_string(id) + " repeated; the first kept");
  }
  return osm;
}

}  // namespace umbra::l2
