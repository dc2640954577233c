// Lanelet2 reader, step 2: node coordinates in metres, from local_x/local_y
// tags or lat/lon through PROJ (a transverse Mercator around the origin, or
// UTM). PROJ pipelines from proj strings need no database, so the result
// does not depend on the installed proj.db.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <memory>

#include <proj.h>

#include "lanelet2_internal.hpp"
#include "umbra/error.hpp"

namespace umbra::l2 {
namespace {

std::string num(double v) {
  char buf[64];
  auto [p, ec] = std::to_chars(buf, buf + sizeof buf, v);  // locale-independent, round-trips
  return std::string(buf, ec == std::errc() ? p : buf);
}

// One PROJ transformation from (lon, lat) degrees to (x east, y north) metres.
class Projector {
 public:
  Projector(const std::string& definition, const Context& cx) : ctx_(proj_context_create()) {
    proj_log_level(ctx_, PJ_LOG_NONE);
    pj_ = proj_create(ctx_, definition.c_str());
    if (!pj_) {
      proj_context_destroy(ctx_);
      throw InputError(cx.name(), 0, "cannot set up the projection \"" + definition + "\"");
    }
  }
  ~Projector() {
    proj_destroy(pj_);
    proj_context_destroy(ctx_);
  }
  Projector(const Projector&) = delete;
  Projector& operator=(const Projector&) = delete;
  std::optional<Vec2> operator()(double lat_deg, double lon_deg) const {
    PJ_COORD c = proj_coord(lon_deg, lat_deg, 0, 0);
    PJ_COORD r = proj_trans(pj_, PJ_FWD, c);
    if (!std::isfinite(r.xy.x) || !std::isfinite(r.xy.y) || r.xy.x == HUGE_VAL) return std::nullopt;
    return Vec2(r.xy.x, r.xy.y);
  }

 private:
  PJ_CONTEXT* ctx_;
  PJ* pj_ = nullptr;
};

std::pair<double, double> origin_of(const OsmData& osm, const Lanelet2Options& opt, const Context& cx) {
  if (opt.origin_latlon_deg) {
    const auto [lat, lon] = *opt.origin_latlon_deg;
    if (!(std::abs(lat) <= 90.0 && std::abs(lon) <= 180.0))
      throw InputError(cx.name(), 0, "origin " + num(lat) + "," + num(lon) + " is not a latitude,longitude in degrees");
    return *opt.origin_latlon_deg;
  }
  if (osm.first_node) {
    const OsmNode& n = osm.nodes.at(*osm.first_node);
    if (n.lat_deg && n.lon_deg) return {*n.lat_deg, *n.lon_deg};
    cx.fail(n.offset, "the first node (the projection's origin) has no lat/lon; give an origin");
  }
  throw InputError(cx.name(), 0, "no node to take the projection's origin from");
}

std::string definition(const OsmData& osm, const Lanelet2Options& opt, const Context& cx) {
  const auto [lat, lon] = origin_of(osm, opt, cx);
  const std::string in = "+proj=pipeline +step +proj=unitconvert +xy_in=deg +xy_out=rad +step ";
  if (opt.projection != Lanelet2Options::Projection::Utm)
    return in + "+proj=tmerc +lat_0=" + num(lat) + " +lon_0=" + num(lon) + " +k=1 +x_0=0 +y_0=0 +ellps=WGS84";
  // Zones are 6° wide from 180° W; 180° E belongs to zone 60.
  const int zone = opt.utm_zone.value_or(std::min(60, static_cast<int>(std::floor((lon + 180.0) / 6.0)) + 1));
  if (zone < 1 || zone > 60) throw InputError(cx.name(), 0, "UTM zone " + std::to_string(zone) + " is not 1..60");
  return in + "+proj=utm +zone=" + std::to_string(zone) + (lat < 0 ? " +south" : "") + " +ellps=WGS84";
}

bool all_local(const OsmData& osm, const std::vector<Id>& ids) {
  for (Id id : ids)
    if (!osm.nodes.at(id).local) return false;
  return !ids.empty();
}

}  // namespace

std::unordered_map<Id, Vec2> project_nodes(const OsmData& osm, const std::vector<Id>& lanelet_nodes,
                                           const std::vector<Id>& other_nodes, const Lanelet2Options& opt,
                                           Context& cx) {
  std::unordered_map<Id, Vec2> out;
  out.reserve(lanelet_nodes.size() + other_nodes.size());
  if (opt.projection == Lanelet2Options::Projection::Auto && all_local(osm, lanelet_nodes)) {
    std::size_t missing = 0;
    for (const auto* ids : {&lanelet_nodes, &other_nodes})
      for (Id id : *ids) {
        const OsmNode& n = osm.nodes.at(id);
        if (n.local) out.emplace(id, *n.local);
        else ++missing;
      }
    if (missing > 0)
      cx.warn(-1, std::to_string(missing) + " occluder node(s) without local_x/local_y left out (lanelets use them)");
    return out;
  }
  if (lanelet_nodes.empty() && other_nodes.empty()) return out;
  if (opt.projection == Lanelet2Options::Projection::Auto) {
    const auto with_local = std::count_if(lanelet_nodes.begin(), lanelet_nodes.end(),
                                          [&](Id id) { return osm.nodes.at(id).local.has_value(); });
    if (with_local > 0)
      cx.warn(-1, std::to_string(lanelet_nodes.size() - static_cast<std::size_t>(with_local)) + " of " +
                      std::to_string(lanelet_nodes.size()) +
                      " lanelet node(s) have no local_x/local_y; every node projected from lat/lon");
  }
  const Projector project(definition(osm, opt, cx), cx);
  const double limit = cx.limits().max_abs_coordinate_m;
  for (const auto* ids : {&lanelet_nodes, &other_nodes})
    for (Id id : *ids) {
      const OsmNode& n = osm.nodes.at(id);
      if (!n.lat_deg || !n.lon_deg) {
        if (ids == &lanelet_nodes) cx.fail(n.offset, "node " + std::to_string(id) + " has no lat/lon");
        continue;
      }
      const std::optional<Vec2> p = project(*n.lat_deg, *n.lon_deg);
      if (!p || std::abs(p->x()) > limit || std::abs(p->y()) > limit)
        cx.fail(n.offset, "node " + std::to_string(id) + " cannot be projected (too far from the origin)");
      out.emplace(id, *p);
    }
  return out;
}

}  // namespace umbra::l2
