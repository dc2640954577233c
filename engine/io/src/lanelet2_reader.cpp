// Lanelet2 reader: OSM primitives (lanelet2_osm.cpp) -> coordinates
// (lanelet2_projection.cpp) -> lanelets with their tags (lanelet2_tags.cpp)
// -> connectivity (lanelet2_topology.cpp), plus the occluder segments.
#include <algorithm>
#include <set>
#include <stdexcept>

#include "lanelet2_internal.hpp"
#include "umbra/error.hpp"
#include "umbra/lanelet2.hpp"

namespace umbra {
namespace {

using namespace l2;

// Beyond this, "coincident" bound ends would join lanelets that do not meet.
constexpr double kMaxToleranceM = 10.0;

// A lanelet relation with its two bound ways resolved.
struct LaneletSource {
  const OsmRelation* rel;
  const OsmWay* left;
  const OsmWay* right;
};

class Builder {
 public:
  Builder(const OsmData& osm, const Lanelet2Options& opt, Context& cx) : osm_(osm), opt_(opt), cx_(cx) {}

  Lanelet2Map build() {
    collect();
    std::vector<Id> lanelet_nodes, other_nodes;
    node_lists(lanelet_nodes, other_nodes);
    xy_ = project_nodes(osm_, lanelet_nodes, other_nodes, opt_, cx_);
    Lanelet2Map map;
    map.scenario.file = cx_.name();
    map.scenario.version = "lanelet2";
    map.scenario.dt_s = 0.1;
    std::vector<std::vector<Id>> left, right;
    for (const LaneletSource& s : sources_) map.scenario.lanelets.push_back(lanelet(s, left, right));
    link_lanelets(map.scenario.lanelets, left, right, opt_.coincident_tolerance_m);
    map.occluder_segments = occluders();
    map.scenario.warnings = cx_.take_warnings();
    return map;
  }

 private:
  const OsmWay& bound_way(const OsmRelation& r, const char* role) const {
    const OsmMember* found = nullptr;
    for (const OsmMember& m : r.members)
      if (m.role == role && m.type == "way") {
        if (found) cx_.fail(m.offset, "lanelet " + std::to_string(r.id) + " has more than one " + role + " way");
        found = &m;
      }
    if (!found) cx_.fail(r.offset, "lanelet " + std::to_string(r.id) + " has no " + role + " way (bound missing)");
    auto it = osm_.ways.find(found->ref);
    if (it == osm_.ways.end())
      cx_.fail(found->offset,
               "lanelet " + std::to_string(r.id) + " references missing way " + std::to_string(found->ref));
    const OsmWay& w = it->second;
    if (w.nodes.size() < 2)
      cx_.fail(w.offset, "way " + std::to_string(found->ref) + " (" + role + " bound of lanelet " +
                             std::to_string(r.id) + ") has " + std::to_string(w.nodes.size()) +
                             " point(s), fewer than 2 points");
    for (Id n : w.nodes)
      if (!osm_.nodes.contains(n))
        cx_.fail(w.offset, "way " + std::to_string(found->ref) + " references missing node " + std::to_string(n));
    return w;
  }

  void collect() {
    for (const OsmRelation& r : osm_.relations) {
      const std::string_view type = tag(r.tags, "type");
      if (type == "lanelet") sources_.push_back({&r, &bound_way(r, "left"), &bound_way(r, "right")});
      else if (type == "multipolygon" && is_occluder_area(r.tags)) occluder_relations_.push_back(&r);
    }
    std::vector<Id> ids;
    for (const auto& [id, w] : osm_.ways)
      if (is_occluder_way(w.tags)) ids.push_back(id);
    std::sort(ids.begin(), ids.end());  // file-independent, deterministic order
    for (Id id : ids) occluder_ways_.push_back(&osm_.ways.at(id));
    for (const OsmRelation* r : occluder_relations_)
      for (const OsmMember& m : r->members) {
        auto it = osm_.ways.find(m.ref);
        if (m.type != "way") continue;
        if (it == osm_.ways.end())
          cx_.warn(m.offset,
                   "multipolygon " + std::to_string(r->id) + ": missing way " + std::to_string(m.ref) + " left out");
        else if (!is_occluder_way(it->second.tags)) occluder_ways_.push_back(&it->second);
      }
  }

  void node_lists(std::vector<Id>& lanelet_nodes, std::vector<Id>& other_nodes) {
    std::set<Id> in_lanelets, others;
    for (const LaneletSource& s : sources_) {
      in_lanelets.insert(s.left->nodes.begin(), s.left->nodes.end());
      in_lanelets.insert(s.right->nodes.begin(), s.right->nodes.end());
    }
    for (const OsmWay* w : occluder_ways_)
      for (Id n : w->nodes)
        if (osm_.nodes.contains(n) && !in_lanelets.contains(n)) others.insert(n);
    lanelet_nodes.assign(in_lanelets.begin(), in_lanelets.end());
    other_nodes.assign(others.begin(), others.end());
  }

  std::vector<Vec2> points(const std::vector<Id>& ids) const {
    std::vector<Vec2> p;
    p.reserve(ids.size());
    for (Id n : ids) p.push_back(xy_.at(n));
    return p;
  }

  Lanelet lanelet(const LaneletSource& s, std::vector<std::vector<Id>>& left, std::vector<std::vector<Id>>& right) {
    Lanelet l;
    l.id = s.rel->id;
    l.line = cx_.line(s.rel->offset);
    std::vector<Id> lids = s.left->nodes, rids = s.right->nodes;
    l.left_bound = points(lids);
    l.right_bound = points(rids);
    orient(l, lids, rids);
    l.left_marking = marking(*s.left);
    l.right_marking = marking(*s.right);
    apply_tagging(*s.rel, l);
    l.speed_limit_mps = speed_limit(*s.rel);
    left.push_back(std::move(lids));
    right.push_back(std::move(rids));
    return l;
  }

  // Ways in OSM run in whichever direction they were drawn; the roles say
  // which bound is left. The right bound is turned to run along the left
  // one (ends nearer), then both are reversed when the left bound lies to
  // the right of that direction (the polygon left, then right reversed, is
  // counter-clockwise), so both run in driving direction with the left
  // bound on the left.
  static void orient(Lanelet& l, std::vector<Id>& lids, std::vector<Id>& rids) {
    const auto& L = l.left_bound;
    const auto& R = l.right_bound;
    if ((L.front() - R.back()).norm() + (L.back() - R.front()).norm() <
        (L.front() - R.front()).norm() + (L.back() - R.back()).norm()) {
      std::reverse(l.right_bound.begin(), l.right_bound.end());
      std::reverse(rids.begin(), rids.end());
    }
    std::vector<Vec2> ring(L.begin(), L.end());
    ring.insert(ring.end(), R.rbegin(), R.rend());
    double twice_area = 0.0;
    for (std::size_t i = 0; i < ring.size(); ++i) {
      const Vec2 a = ring[i] - ring[0], b = ring[(i + 1) % ring.size()] - ring[0];
      twice_area += a.x() * b.y() - a.y() * b.x();
    }
    if (twice_area > 0.0) {
      std::reverse(l.left_bound.begin(), l.left_bound.end());
      std::reverse(l.right_bound.begin(), l.right_bound.end());
      std::reverse(lids.begin(), lids.end());
      std::reverse(rids.begin(), rids.end());
    }
  }

  // Once per way, so that a way two lanelets share warns once.
  LineMarking marking(const OsmWay& w) {
    auto it = markings_.find(&w);
    if (it == markings_.end()) it = markings_.emplace(&w, line_marking(w, cx_)).first;
    return it->second;
  }

  void apply_tagging(const OsmRelation& r, Lanelet& l) {
    const LaneletTagging t = lanelet_tagging(r, cx_);
    l.types = {t.type};
    (t.one_way ? l.users_one_way : l.users_bidirectional) = t.users;
  }

  std::optional<double> speed_limit(const OsmRelation& r) {
    const std::string who = "lanelet " + std::to_string(r.id);
    if (has_tag(r.tags, "speed_limit")) {
      const std::string_view v = tag(r.tags, "speed_limit");
      if (auto mps = parse_speed_mps(v)) return mps;
      cx_.warn(r.offset, who + ": speed_limit \"" + std::string(v) + "\" is not a speed; ignored");
    }
    std::optional<double> out;
    for (const OsmMember& m : r.members) {
      if (m.role != "regulatory_element") continue;
      auto it = osm_.relation_index.find(m.ref);
      if (it == osm_.relation_index.end()) {
        cx_.warn(m.offset, who + ": missing regulatory element " + std::to_string(m.ref) + " ignored");
        continue;
      }
      const OsmRelation& re = osm_.relations[it->second];
      if (tag(re.tags, "subtype") != "speed_limit") continue;
      const std::optional<double> v = speed_limit_element_mps(re, osm_);
      if (!v) cx_.warn(re.offset, "speed limit " + std::to_string(re.id) + " gives no speed; ignored");
      else out = std::min(out.value_or(*v), *v);
    }
    return out;
  }

  std::vector<OccluderSegment> occluders() const {
    std::vector<OccluderSegment> out;
    for (const OsmWay* w : occluder_ways_) {
      std::vector<Vec2> p;
      for (Id n : w->nodes)
        if (auto it = xy_.find(n); it != xy_.end()) p.push_back(it->second);
      for (std::size_t i = 1; i < p.size(); ++i) out.push_back({p[i - 1], p[i]});
      const bool area = tag(w->tags, "area") == "yes";
      if (area && p.size() > 2 && w->nodes.front() != w->nodes.back()) out.push_back({p.back(), p.front()});
    }
    return out;
  }

  const OsmData& osm_;
  const Lanelet2Options& opt_;
  Context& cx_;
  std::vector<LaneletSource> sources_;
  std::vector<const OsmRelation*> occluder_relations_;
  std::vector<const OsmWay*> occluder_ways_;
  std::unordered_map<Id, Vec2> xy_;
  std::unordered_map<const OsmWay*, LineMarking> markings_;
};

}  // namespace

Lanelet2Map read_lanelet2_string(std::string_view xml, const std::string& name, const Lanelet2Options& opt,
                                 const ReaderLimits& limits) {
  // Options come from code (or are checked by the programs): misuse.
  if (!(opt.coincident_tolerance_m >= 0.0 && opt.coincident_tolerance_m <= kMaxToleranceM))
    throw std::invalid_argument("Lanelet2Options::coincident_tolerance_m must be in [0, 10] m");
  io_detail::check_xml_size(xml, name, limits.max_file_bytes);
  const io_detail::LineIndex lines(xml);
  pugi::xml_document doc;
  io_detail::parse_xml_bounded(xml, name, limits.max_file_bytes, lines, doc);
  Context cx(name, lines, limits);
  const OsmData osm = parse_osm(doc, cx);
  return Builder(osm, opt, cx).build();
}

Lanelet2Map read_lanelet2_file(const std::string& path, const Lanelet2Options& opt, const ReaderLimits& limits) {
  return read_lanelet2_string(io_detail::read_file_bounded(path, limits.max_file_bytes), path, opt, limits);
}

}  // namespace umbra
