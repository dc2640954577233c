// The Lanelet2 reader's parts (internal to engine/io): the OSM primitives as
// read, the projection, the tag meanings and the connectivity.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include <pugixml.hpp>

#include "umbra/lanelet2.hpp"
#include "xml_input.hpp"

namespace umbra::l2 {

using Tags = std::vector<std::pair<std::string, std::string>>;
// The value of tag k, or "" when absent.
std::string_view tag(const Tags& tags, std::string_view k);
bool has_tag(const Tags& tags, std::string_view k);

struct OsmNode {
  std::optional<double> lat_deg, lon_deg;
  std::optional<Vec2> local;  // local_x/local_y tags
  std::ptrdiff_t offset = 0;  // byte offset in the file
};
struct OsmWay {
  std::vector<Id> nodes;
  Tags tags;
  std::ptrdiff_t offset = 0;
};
struct OsmMember {
  std::string type, role;
  Id ref = 0;
  std::ptrdiff_t offset = 0;
};
struct OsmRelation {
  Id id = 0;
  std::vector<OsmMember> members;
  Tags tags;
  std::ptrdiff_t offset = 0;
};
struct OsmData {
  std::unordered_map<Id, OsmNode> nodes;
  std::unordered_map<Id, OsmWay> ways;
  std::vector<OsmRelation> relations;  // in file order
  std::unordered_map<Id, std::size_t> relation_index;
  std::optional<Id> first_node;
};

// Messages and limits of one read.
class Context {
 public:
  Context(std::string name, const io_detail::LineIndex& lines, const ReaderLimits& limits)
      : name_(std::move(name)), lines_(lines), limits_(limits) {}
  [[noreturn]] void fail(std::ptrdiff_t offset, const std::string& what) const;
  void warn(std::ptrdiff_t offset, const std::string& what);
  int line(std::ptrdiff_t offset) const { return lines_.line_of(offset); }
  const std::string& name() const { return name_; }
  const ReaderLimits& limits() const { return limits_; }
  std::vector<std::string> take_warnings() { return std::move(warnings_); }

 private:
  std::string name_;
  const io_detail::LineIndex& lines_;
  const ReaderLimits& limits_;
  std::vector<std::string> warnings_;
};

// lanelet2_osm.cpp: nodes, ways and relations of an <osm> root.
OsmData parse_osm(const pugi::xml_document& doc, Context& cx);

// lanelet2_projection.cpp: metres for the given nodes (each must exist).
// `lanelet_nodes` decides Auto (local_x/local_y when all of them have both).
// Nodes that cannot be placed (no lat/lon) are left out when optional, an
// InputError when in lanelet_nodes.
std::unordered_map<Id, Vec2> project_nodes(const OsmData& osm, const std::vector<Id>& lanelet_nodes,
                                           const std::vector<Id>& other_nodes, const Lanelet2Options& opt, Context& cx);

// lanelet2_tags.cpp: what tags mean.
struct LaneletTagging {
  LaneletType type = LaneletType::Unknown;
  bool pedestrian = false;  // walkway, crosswalk, stairs
  std::vector<std::string> users;
  bool one_way = true;
};
LaneletTagging lanelet_tagging(const OsmRelation& r, Context& cx);
LineMarking line_marking(const OsmWay& w, Context& cx);
// A speed given as "50", "50 km/h", "30mph", "13.9 m/s" (no unit: km/h).
std::optional<double> parse_speed_mps(std::string_view v);
// The speed of a regulatory element subtype=speed_limit (its speed_limit
// tag, its sign_type, or the subtype of a traffic sign way it refers to).
std::optional<double> speed_limit_element_mps(const OsmRelation& r, const OsmData& osm);
bool is_occluder_way(const Tags& tags);
bool is_occluder_area(const Tags& tags);

// lanelet2_topology.cpp: successors, predecessors and neighbours from shared
// bound nodes. left/right hold each lanelet's bound node ids in driving
// direction (the same order as its bounds' points).
void link_lanelets(std::vector<Lanelet>& lanelets, const std::vector<std::vector<Id>>& left,
                   const std::vector<std::vector<Id>>& right, double tolerance_m);

}  // namespace umbra::l2
