#include "umbra/polygon_occlusion.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <limits>
#include <utility>

#include <geos_c.h>

#include "umbra/error.hpp"

namespace umbra {
namespace {

// Shadow quads reach this far beyond the farthest point they must cover, so
// their far edge lies safely outside the sensor disc.
constexpr double kShadowMarginM = 1.0;
// Target outlines are tested this much nearer to the sensor: an occluder's
// own front edge is the boundary of the visible area, and a touch is not a
// robust floating-point predicate; a point 1 cm in front of it is.
constexpr double kTargetNudgeM = 0.01;
// Lanelet polygons at a component's smallest s are cut by the rung there,
// widened by this much beyond the bounds: the lane frame's resampled bounds
// cut polygon corners by less than this, and the cut is clipped to the
// lanelet polygon afterwards.
constexpr double kRungPadM = 0.25;
// A polygon vertex counts as on a lanelet when it is within this of it
// (vertices of clipped pieces lie on the lanelet boundary).
constexpr double kOnLaneTolM = 0.05;

// Snap-rounding grids for overlays that fail in floating point, finest
// first: 1 um, then 0.1 mm (far below any area the engine reports).
constexpr double kSnapGridsM[] = {1e-6, 1e-4};

extern "C" void geos_error_handler(const char* message, void* userdata) {
  static_cast<std::string*>(userdata)->assign(message ? message : "unknown GEOS error");
}

// The chain along `path` (lanelet indices from its start), its lanelets marked
// as covered.
LaneChain chain_along(const RoadNetwork& net, const std::vector<int>& path, std::vector<char>& covered) {
  LaneChain c;
  double s0 = 0;
  for (int l : path) {
    c.lanes.push_back(l);
    c.s0_m.push_back(s0);
    s0 += net.lane(l).length();
    covered[static_cast<std::size_t>(l)] = 1;
  }
  return c;
}

}  // namespace

std::vector<LaneChain> lane_chains(const RoadNetwork& net, double max_length_m, std::size_t max_chains,
                                   const std::string& file) {
  std::vector<LaneChain> out;
  std::vector<char> covered(net.size(), 0);
  std::vector<int> path;
  // Depth-first over successor paths; a lanelet already on the path ends it
  // (cycles), so every path is finite.
  auto walk = [&](auto&& self, int lane, double length) -> void {
    path.push_back(lane);
    length += net.lane(lane).length();
    std::vector<int> next;
    if (length < max_length_m)
      for (int s : net.lane(lane).successors)
        if (std::find(path.begin(), path.end(), s) == path.end()) next.push_back(s);
    if (next.empty()) {
      if (out.size() >= max_chains)
        throw InputError(file, 0,
                         "the road network has more than " + std::to_string(max_chains) +
                             " lane chains (the polygon_max_chains budget)");
      out.push_back(chain_along(net, path, covered));
    } else {
      for (int s : next) self(self, s, length);
    }
    path.pop_back();
  };
  for (const Lane& l : net.lanes())
    if (l.predecessors.empty()) walk(walk, l.index, 0.0);
  for (const Lane& l : net.lanes())
    if (!covered[static_cast<std::size_t>(l.index)]) walk(walk, l.index, 0.0);
  return out;
}

namespace {

// An owning GEOS geometry handle bound to its context.
class Geom {
 public:
  Geom() = default;
  Geom(GEOSContextHandle_t c, GEOSGeometry* g) : c_(c), g_(g) {}
  Geom(Geom&& o) noexcept : c_(o.c_), g_(std::exchange(o.g_, nullptr)) {}
  Geom& operator=(Geom&& o) noexcept {
    if (this != &o) {
      reset();
      c_ = o.c_;
      g_ = std::exchange(o.g_, nullptr);
    }
    return *this;
  }
  Geom(const Geom&) = delete;
  Geom& operator=(const Geom&) = delete;
  ~Geom() { reset(); }
  void reset() {
    if (g_) GEOSGeom_destroy_r(c_, g_);
    g_ = nullptr;
  }
  GEOSGeometry* get() const { return g_; }
  GEOSGeometry* release() { return std::exchange(g_, nullptr); }
  explicit operator bool() const { return g_ != nullptr; }

 private:
  GEOSContextHandle_t c_ = nullptr;
  GEOSGeometry* g_ = nullptr;
};

}  // namespace

// All GEOS state of one engine: its own context (GEOS contexts are not shared
// between threads), the road and chain polygons, and the tracked sets.
struct PolygonOcclusion::Geos {
  GEOSContextHandle_t ctx = nullptr;
  std::string error;
  std::string file;
  int quad_segs = 8;
  Geom road, road_buffered;
  const GEOSPreparedGeometry* road_buffered_prep = nullptr;
  std::vector<Geom> lane;                 // per lanelet, valid, local frame
  std::vector<Geom> chain;                // per chain: union of its lanelets
  std::vector<std::vector<Geom>> suffix;  // per chain and position k: union of lanes after k (may be empty)
  std::vector<Geom> tracked;              // per chain: occluded set (empty geometry when none)
  Geom visible;                           // last step: visible road
  Geom occluded;                          // last step: occluded road (union over chains)

  explicit Geos(const std::string& f) : file(f) {
    ctx = GEOS_init_r();
    GEOSContext_setErrorMessageHandler_r(ctx, geos_error_handler, &error);
  }
  ~Geos() {
    if (road_buffered_prep) GEOSPreparedGeom_destroy_r(ctx, road_buffered_prep);
    lane.clear();
    chain.clear();
    suffix.clear();
    tracked.clear();
    road.reset();
    road_buffered.reset();
    visible.reset();
    occluded.reset();
    GEOS_finish_r(ctx);
  }
  Geos(const Geos&) = delete;
  Geos& operator=(const Geos&) = delete;

  Geom check(GEOSGeometry* g, const char* what) {
    if (!g) throw InternalError(std::string("polygon variant: GEOS ") + what + " failed: " + error);
    return Geom(ctx, g);
  }
  Geom empty() { return check(GEOSGeom_createEmptyPolygon_r(ctx), "empty polygon"); }
  Geom clone(const Geom& g) { return check(GEOSGeom_clone_r(ctx, g.get()), "clone"); }
  Geom clone(const GEOSGeometry* g) { return check(GEOSGeom_clone_r(ctx, g), "clone"); }
  // A polygon from one ring (closed here); repaired when invalid (folded
  // bounds, bow ties), keeping only its polygonal part.
  Geom polygon(const std::vector<Vec2>& ring) {
    if (ring.size() < 3) return empty();
    GEOSCoordSequence* cs = GEOSCoordSeq_create_r(ctx, static_cast<unsigned>(ring.size() + 1), 2);
    for (std::size_t i = 0; i <= ring.size(); ++i) {
      const Vec2& p = ring[i % ring.size()];
      GEOSCoordSeq_setXY_r(ctx, cs, static_cast<unsigned>(i), p.x(), p.y());
    }
    GEOSGeometry* shell = GEOSGeom_createLinearRing_r(ctx, cs);
    if (!shell) throw InternalError("polygon variant: GEOS ring failed: " + error);
    Geom g = check(GEOSGeom_createPolygon_r(ctx, shell, nullptr, 0), "polygon");
    return valid(std::move(g));
  }
  Geom valid(Geom g) {
    if (GEOSisValid_r(ctx, g.get()) == 1) return g;
    Geom fixed = check(GEOSMakeValid_r(ctx, g.get()), "make valid");
    return polygonal(std::move(fixed));
  }
  // Only the polygons of a collection (MakeValid may add lines and points).
  Geom polygonal(Geom g) {
    const int type = GEOSGeomTypeId_r(ctx, g.get());
    if (type == GEOS_POLYGON || type == GEOS_MULTIPOLYGON) return g;
    if (type != GEOS_GEOMETRYCOLLECTION) return empty();  // lines or points only
    std::vector<Geom> parts;
    const int n = GEOSGetNumGeometries_r(ctx, g.get());
    for (int i = 0; i < n; ++i) {
      const GEOSGeometry* p = GEOSGetGeometryN_r(ctx, g.get(), i);
      const int t = GEOSGeomTypeId_r(ctx, p);
      if (t == GEOS_POLYGON || t == GEOS_MULTIPOLYGON) parts.push_back(clone(p));
    }
    return union_all(std::move(parts));
  }
  // Overlays run in floating point first (exact where it succeeds); on a
  // robustness failure (TopologyException: nearly collinear edges, common
  // where lanelet bounds share a line) they are redone with snap-rounding to
  // a kSnapGridM grid, which GEOS's OverlayNG guarantees to succeed. The
  // snapped result moves vertices by at most half the grid.
  // Results keep only their polygons (and so stay valid overlay inputs):
  // collapsed slivers can come back as lines or points, and GEOS rejects
  // mixed-dimension inputs.
  template <class Float, class Snapped>
  Geom robust(Float f, Snapped g, const char* what, bool polygons_only = true) {
    GEOSGeometry* r = f();
    for (std::size_t i = 0; !r && i < std::size(kSnapGridsM); ++i) r = g(kSnapGridsM[i]);
    Geom out = check(r, what);
    return polygons_only ? polygonal(std::move(out)) : std::move(out);
  }
  Geom intersection(const Geom& a, const Geom& b, bool polygons_only = true) {
    return robust([&] { return GEOSIntersection_r(ctx, a.get(), b.get()); },
                  [&](double grid) { return GEOSIntersectionPrec_r(ctx, a.get(), b.get(), grid); }, "intersection",
                  polygons_only);
  }
  Geom difference(const Geom& a, const Geom& b) {
    return robust([&] { return GEOSDifference_r(ctx, a.get(), b.get()); },
                  [&](double grid) { return GEOSDifferencePrec_r(ctx, a.get(), b.get(), grid); }, "difference");
  }
  Geom unite(const Geom& a, const Geom& b) {
    return robust([&] { return GEOSUnion_r(ctx, a.get(), b.get()); },
                  [&](double grid) { return GEOSUnionPrec_r(ctx, a.get(), b.get(), grid); }, "union");
  }
  // Union of world rings, in the frame whose origin is `origin`.
  Geom union_of_rings(const std::vector<std::vector<Vec2>>& rings, const Vec2& origin) {
    std::vector<Geom> parts;
    for (const std::vector<Vec2>& r : rings) {
      std::vector<Vec2> ring = r;
      for (Vec2& p : ring) p -= origin;
      Geom p = polygon(ring);
      if (!is_empty(p)) parts.push_back(std::move(p));
    }
    return union_all(std::move(parts));
  }
  // Union of many (takes them); polygonal result, empty when none.
  Geom union_all(std::vector<Geom> parts) {
    if (parts.empty()) return empty();
    if (parts.size() == 1) return std::move(parts[0]);
    std::vector<GEOSGeometry*> raw;
    raw.reserve(parts.size());
    for (Geom& p : parts) raw.push_back(p.release());
    Geom coll =
        check(GEOSGeom_createCollection_r(ctx, GEOS_GEOMETRYCOLLECTION, raw.data(), static_cast<unsigned>(raw.size())),
              "collection");
    return robust([&] { return GEOSUnaryUnion_r(ctx, coll.get()); },
                  [&](double grid) { return GEOSUnaryUnionPrec_r(ctx, coll.get(), grid); }, "unary union");
  }
  double area(const Geom& g) {
    double a = 0;
    if (GEOSArea_r(ctx, g.get(), &a) != 1) throw InternalError("polygon variant: GEOS area failed: " + error);
    return a;
  }
  bool is_empty(const Geom& g) { return GEOSisEmpty_r(ctx, g.get()) == 1; }
  // The polygons of a polygonal geometry, as separate geometries.
  std::vector<Geom> components(const Geom& g) {
    std::vector<Geom> out;
    if (is_empty(g)) return out;
    const int n = GEOSGetNumGeometries_r(ctx, g.get());
    for (int i = 0; i < n; ++i) {
      const GEOSGeometry* p = GEOSGetGeometryN_r(ctx, g.get(), i);
      const int t = GEOSGeomTypeId_r(ctx, p);
      if ((t == GEOS_POLYGON || t == GEOS_MULTIPOLYGON) && GEOSisEmpty_r(ctx, p) != 1) out.push_back(clone(p));
    }
    return out;
  }
  // Coordinates of a ring (or line), closing point included.
  std::vector<Vec2> coords(const GEOSGeometry* ring) {
    std::vector<Vec2> out;
    const GEOSCoordSequence* cs = GEOSGeom_getCoordSeq_r(ctx, ring);
    unsigned n = 0;
    if (!cs || !GEOSCoordSeq_getSize_r(ctx, cs, &n)) return out;
    out.reserve(n);
    for (unsigned i = 0; i < n; ++i) {
      double x = 0, y = 0;
      GEOSCoordSeq_getXY_r(ctx, cs, i, &x, &y);
      out.emplace_back(x, y);
    }
    return out;
  }
  // Shells and holes of every polygon, shifted by `shift`.
  std::vector<std::vector<Vec2>> rings(const Geom& g, const Vec2& shift) {
    std::vector<std::vector<Vec2>> out;
    if (!g) return out;
    for (const Geom& p : components(g))
      for (std::vector<Vec2>& r : polygon_rings(p, shift)) out.push_back(std::move(r));
    return out;
  }
  // The shell, then the holes, of one polygon, shifted by `shift`.
  std::vector<std::vector<Vec2>> polygon_rings(const Geom& p, const Vec2& shift) {
    std::vector<std::vector<Vec2>> out;
    auto add = [&](const GEOSGeometry* r) {
      std::vector<Vec2> c = coords(r);
      for (Vec2& q : c) q += shift;
      if (c.size() >= 4) out.push_back(std::move(c));
    };
    add(GEOSGetExteriorRing_r(ctx, p.get()));
    const int holes = GEOSGetNumInteriorRings_r(ctx, p.get());
    for (int h = 0; h < holes; ++h) add(GEOSGetInteriorRingN_r(ctx, p.get(), h));
    return out;
  }
  // Where a tracked piece starts along its chain: the lanelet position k and
  // the arc length on it of the piece's smallest chain s. The minimum over a
  // region lies on its shell (s has no interior extremum), so the shell's
  // vertices decide; each is projected onto the chain's lanelets it lies on.
  struct ChainPos {
    std::size_t k = 0;
    double s_m = 0;
  };
  const RoadNetwork* net = nullptr;
  Vec2 origin{0, 0};
  ChainPos smallest_s(const LaneChain& c, const Geom& piece) {
    ChainPos best{0, 0};
    double best_s = std::numeric_limits<double>::infinity();
    double fallback_excess = std::numeric_limits<double>::infinity();
    ChainPos fallback{0, 0};
    for (const Geom& p : components(piece)) {
      for (const Vec2& q : coords(GEOSGetExteriorRing_r(ctx, p.get()))) {
        const Vec2 w = q + origin;
        for (std::size_t k = 0; k < c.lanes.size(); ++k) {
          const Lane& l = net->lane(c.lanes[k]);
          if (w.x() < l.box.lo.x() - kRungPadM || w.x() > l.box.hi.x() + kRungPadM ||
              w.y() < l.box.lo.y() - kRungPadM || w.y() > l.box.hi.y() + kRungPadM)
            continue;
          const auto f = l.frame.project(w);
          if (!f) continue;
          const double s = std::clamp(f->s, 0.0, l.length());
          const double excess = std::max({-f->s, f->s - l.length(), std::abs(f->d) - l.frame.half_width(s)});
          if (excess <= kOnLaneTolM) {
            if (c.s0_m[k] + s < best_s) {
              best_s = c.s0_m[k] + s;
              best = {k, s};
            }
          } else if (excess < fallback_excess) {
            fallback_excess = excess;
            fallback = {k, s};
          }
        }
      }
    }
    // A piece lies in its chain, so some lanelet holds each vertex; should
    // none (numerical slivers), the nearest lanelet decides.
    return std::isfinite(best_s) ? best : fallback;
  }
  // The part of chain `ci` at or after position p: lanelet k from the rung
  // at p.s_m on (clipped to the lanelet polygon), and the lanelets after k.
  Geom downstream(std::size_t ci, const LaneChain& c, ChainPos p) {
    if (p.k == 0 && p.s_m <= 0) return clone(chain[ci]);
    const Lane& l = net->lane(c.lanes[p.k]);
    const std::vector<double>& arc = l.frame.arc_lengths();
    std::vector<double> ss{p.s_m};
    for (double s : arc)
      if (s > p.s_m) ss.push_back(s);
    if (ss.size() < 2) ss.push_back(l.length());
    std::vector<Vec2> ring;
    for (double s : ss) ring.push_back(l.frame.point(s, l.frame.half_width(s) + kRungPadM) - origin);
    for (auto it = ss.rbegin(); it != ss.rend(); ++it)
      ring.push_back(l.frame.point(*it, -(l.frame.half_width(*it) + kRungPadM)) - origin);
    Geom part = intersection(polygon(ring), lane[static_cast<std::size_t>(c.lanes[p.k])]);
    const Geom& rest = suffix[ci][p.k];
    return is_empty(rest) ? std::move(part) : unite(part, rest);
  }
  Geom line(const Vec2& a, const Vec2& b) {
    GEOSCoordSequence* cs = GEOSCoordSeq_create_r(ctx, 2, 2);
    GEOSCoordSeq_setXY_r(ctx, cs, 0, a.x(), a.y());
    GEOSCoordSeq_setXY_r(ctx, cs, 1, b.x(), b.y());
    return check(GEOSGeom_createLineString_r(ctx, cs), "line");
  }
};

struct PolygonOcclusion::View {
  Geom disc;     // sensor disc (inscribed polygon)
  Geom sensor;   // the disc, or the sector of the field of view
  Geom shadows;  // union of every occluder edge's shadow quad
  Geom seen;     // sensor minus shadows (off the road too)
};

// Construction: the lane chains (budget: polygon_max_chains) and their
// speeds, then the GEOS state: lanelet and road polygons, chain polygons.
PolygonOcclusion::PolygonOcclusion(const RoadNetwork& net, const EngineConfig& cfg, double dt_s,
                                   const std::string& file)
    : OcclusionModel(net, cfg, dt_s, file) {
  chains_ = lane_chains(net, cfg.polygon_chain_length_m, cfg.polygon_max_chains, file);
  set_chain_speeds();
  g_ = std::make_unique<Geos>(file);
  Geos& G = *g_;
  G.net = &net;
  G.origin = origin_;
  G.quad_segs = cfg.polygon_buffer_quadrant_segments;
  build_road();
  build_chain_polygons();
  G.visible = G.empty();
  G.occluded = G.empty();
}

// A chain propagates at its fastest lanelet's speed (never under-propagates),
// both ways when some lanelet is walkable.
void PolygonOcclusion::set_chain_speeds() {
  for (LaneChain& c : chains_) {
    for (int l : c.lanes) {
      c.speed_mps = std::max(c.speed_mps, propagation_speed_mps(net_.lane(l), cfg_));
      c.both_ways = c.both_ways || net_.lane(l).walkable;
    }
  }
}

// Lanelet polygons (local frame, valid), the road as their union and its
// area, and the road buffered by polygon_road_buffer_m (prepared) for targets.
void PolygonOcclusion::build_road() {
  Geos& G = *g_;
  std::vector<Geom> lanes;
  for (const Lane& l : net_.lanes()) {
    std::vector<Vec2> ring = l.polygon;
    for (Vec2& p : ring) p -= origin_;
    G.lane.push_back(G.polygon(ring));
    lanes.push_back(G.clone(G.lane.back()));
  }
  G.road = G.union_all(std::move(lanes));
  road_area_m2_ = G.area(G.road);
  G.road_buffered = G.check(GEOSBufferWithStyle_r(G.ctx, G.road.get(), cfg_.polygon_road_buffer_m, G.quad_segs,
                                                  GEOSBUF_CAP_ROUND, GEOSBUF_JOIN_ROUND, 5.0),
                            "road buffer");
  G.road_buffered_prep = GEOSPrepare_r(G.ctx, G.road_buffered.get());
  if (!G.road_buffered_prep) throw InternalError("polygon variant: GEOS prepare failed: " + G.error);
}

// Per chain: the union of the lanelets after each position (suffix, built
// from the end), the whole chain, and an empty tracked set.
void PolygonOcclusion::build_chain_polygons() {
  Geos& G = *g_;
  for (const LaneChain& c : chains_) {
    const std::size_t n = c.lanes.size();
    std::vector<Geom> suffix(n);
    suffix[n - 1] = G.empty();
    for (std::size_t k = n - 1; k-- > 0;)
      suffix[k] = G.is_empty(suffix[k + 1]) ? G.clone(G.lane[static_cast<std::size_t>(c.lanes[k + 1])])
                                            : G.unite(G.lane[static_cast<std::size_t>(c.lanes[k + 1])], suffix[k + 1]);
    G.chain.push_back(n == 1 ? G.clone(G.lane[static_cast<std::size_t>(c.lanes[0])])
                             : G.unite(G.lane[static_cast<std::size_t>(c.lanes[0])], suffix[0]));
    G.suffix.push_back(std::move(suffix));
    G.tracked.push_back(G.empty());
  }
}

PolygonOcclusion::~PolygonOcclusion() = default;

void PolygonOcclusion::reset() {
  initialised_ = false;
  for (Geom& t : g_->tracked) t = g_->empty();
}

std::vector<std::vector<Vec2>> PolygonOcclusion::visible_rings() const { return g_->rings(g_->visible, origin_); }
std::vector<std::vector<Vec2>> PolygonOcclusion::occluded_rings() const { return g_->rings(g_->occluded, origin_); }

std::vector<PolygonRings> union_of_polygons(const std::vector<std::vector<Vec2>>& rings) {
  std::vector<PolygonRings> out;
  if (rings.empty() || rings.front().empty()) return out;
  PolygonOcclusion::Geos G("");
  const Vec2 origin = rings.front().front();  // local coordinates keep the digits
  const Geom u = G.union_of_rings(rings, origin);
  for (const Geom& p : G.components(u)) {
    PolygonRings poly = G.polygon_rings(p, origin);
    if (!poly.empty()) out.push_back(std::move(poly));
  }
  return out;
}

VisibleOverlap PolygonOcclusion::visible_overlap(const std::vector<std::vector<Vec2>>& world_polygons) const {
  Geos& G = *g_;
  Geom u = G.union_of_rings(world_polygons, origin_);
  VisibleOverlap o;
  o.set_m2 = G.area(u);
  o.intersection_m2 = G.area(G.intersection(u, G.visible));
  return o;
}

// Steps (docs/polygon-variant.md): per sensor (1) its disc and shape, (2)
// occluder edges, (3) the union of their shadows and what it sees; then (4)
// the union over the sensors and the visible road, (5) tracking per lane
// chain, (6) visible targets (seen by some sensor).
void PolygonOcclusion::compute(int step, const EgoState&, const Outlines& occluders, const Outlines& targets,
                               StepResult& res) {
  std::vector<View> views(sensors_.size());
  for (std::size_t k = 0; k < sensors_.size(); ++k) sensor_view(k, occluders, views[k]);
  View v = union_view(views);
  visible_road(v, res);
  track_chains(step, v, res);
  for (std::size_t k = 0; k < sensors_.size(); ++k)
    mark_visible_targets(poses_[k].position - origin_, targets, views[k]);
}

// Steps 1 to 3 for sensor k: disc, shape, shadows of the outlines that do not
// hold it, and what it sees (shape minus shadows, off the road too).
void PolygonOcclusion::sensor_view(std::size_t k, const Outlines& occluders, View& v) const {
  const Vec2 e = poses_[k].position - origin_;
  sensor_shape(e, poses_[k].heading_rad, sensors_[k], v);
  bool blind = false;  // the sensor is inside a circle: it sees nothing
  const std::vector<Edge> edges = occluder_edges(e, occluders, k, blind);
  shadow_union(e, edges, blind, sensors_[k].range_m, v);
  v.seen = g_->difference(v.sensor, v.shadows);
}

// Step 4a: the discs and what is seen, united over the sensors (one sensor:
// its own, unchanged).
PolygonOcclusion::View PolygonOcclusion::union_view(const std::vector<View>& views) const {
  Geos& G = *g_;
  View u;
  if (views.size() == 1) {
    u.disc = G.clone(views[0].disc);
    u.seen = G.clone(views[0].seen);
    return u;
  }
  std::vector<Geom> discs, seen;
  for (const View& v : views) {
    discs.push_back(G.clone(v.disc));
    seen.push_back(G.clone(v.seen));
  }
  u.disc = G.union_all(std::move(discs));
  u.seen = G.union_all(std::move(seen));
  return u;
}

// Step 1: sensor disc (inscribed polygon) and field of view (the disc, or a
// sector from the sensor around `heading_rad`).
void PolygonOcclusion::sensor_shape(const Vec2& e, double orientation_rad, const SensorMount& m, View& v) const {
  Geos& G = *g_;
  const double R = m.range_m;
  const int nv = cfg_.polygon_sensor_vertices;
  std::vector<Vec2> ring;
  for (int k = 0; k < nv; ++k) {
    const double a = 2 * M_PI * k / nv;
    ring.push_back(e + R * Vec2(std::cos(a), std::sin(a)));
  }
  v.disc = G.polygon(ring);
  if (m.fov_deg >= 360.0) {
    v.sensor = G.clone(v.disc);
  } else {
    const double half = 0.5 * m.fov_deg * M_PI / 180.0;
    const int n = std::max(2, static_cast<int>(std::ceil(nv * m.fov_deg / 360.0)));
    ring.assign(1, e);
    for (int k = 0; k <= n; ++k) {
      const double a = orientation_rad - half + 2 * half * k / n;
      ring.push_back(e + R * Vec2(std::cos(a), std::sin(a)));
    }
    v.sensor = G.polygon(ring);
  }
}

// Step 2: occluder edges, sorted and unique: segments as given, circles as
// inscribed polygons; outlines holding sensor k are skipped. The sensor
// inside a circle sees nothing (as in GridOcclusion): `blind`.
std::vector<PolygonOcclusion::Edge> PolygonOcclusion::occluder_edges(const Vec2& e, const Outlines& occluders,
                                                                     std::size_t k, bool& blind) const {
  std::vector<Edge> edges;
  auto add_edge = [&](double ax, double ay, double bx, double by) {
    // Canonical direction, so the set of edges (not their order or
    // orientation) decides the result.
    if (std::make_pair(bx, by) < std::make_pair(ax, ay)) {
      std::swap(ax, bx);
      std::swap(ay, by);
    }
    edges.push_back({ax, ay, bx, by});
  };
  for (const Segment& g : static_segments_) add_edge(g.ax, g.ay, g.bx, g.by);
  for (const Segment& g : occluders.segments)
    if (usable(g) && occludes(g.owner, k)) add_edge(g.ax, g.ay, g.bx, g.by);
  const int cv = cfg_.polygon_circle_vertices;
  for (const Circle& c : occluders.circles) {
    if (!usable(c) || !occludes(c.owner, k)) continue;
    const Vec2 cc(c.cx, c.cy);
    const double r = c.radius_m;
    if ((cc - e).norm() < r) {
      blind = true;
      continue;
    }
    // Only the edges facing the sensor: for a convex outline seen from
    // outside, their shadows already cover the footprint and everything
    // behind it.
    for (int j = 0; j < cv; ++j) {
      const double a0 = 2 * M_PI * j / cv, a1 = 2 * M_PI * (j + 1) / cv;
      const Vec2 p = cc + r * Vec2(std::cos(a0), std::sin(a0)), q = cc + r * Vec2(std::cos(a1), std::sin(a1));
      const Vec2 m = 0.5 * (p + q);
      if ((m - cc).dot(m - e) < 0) add_edge(p.x(), p.y(), q.x(), q.y());
    }
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  return edges;
}

// Step 3: the union of the shadow quads. Per edge piece a, b the region
// between the rays from the sensor through a and b, from the edge out to a far
// chord at one distance D for all quads (see shadow_pieces); the whole disc
// when blind.
void PolygonOcclusion::shadow_union(const Vec2& e, const std::vector<Edge>& edges, bool blind, double range_m,
                                    View& v) const {
  Geos& G = *g_;
  double far = range_m;
  const std::vector<ShadowPiece> pieces = shadow_pieces(e, edges, range_m, far);
  const double D = std::sqrt(2.0) * (far + kShadowMarginM);
  std::vector<Geom> quads;
  quads.reserve(pieces.size() + 1);
  for (const ShadowPiece& p : pieces) {
    const Vec2 ua = p.a - e, ub = p.b - e;
    if (ua.norm() <= 0 || ub.norm() <= 0) continue;
    Geom q = G.polygon({p.a, p.b, e + D * ub.normalized(), e + D * ua.normalized()});
    if (!G.is_empty(q)) quads.push_back(std::move(q));
  }
  if (blind) quads.push_back(G.clone(v.disc));
  v.shadows = G.union_all(std::move(quads));
}

// Step 3a: the edges that shadow something in range, as pieces of at most 90
// deg seen from the sensor: longer edges are split at the bisecting ray, so
// cos(half angle) >= 1/sqrt(2) and one far distance D keeps every chord
// outside the disc; with one D, quads of edges sharing a vertex share that
// ray's side exactly, so the union nodes cleanly. `far` grows to the farthest
// end point.
std::vector<PolygonOcclusion::ShadowPiece> PolygonOcclusion::shadow_pieces(const Vec2& e,
                                                                           const std::vector<Edge>& edges,
                                                                           double range_m, double& far) const {
  const double R = range_m;
  std::vector<ShadowPiece> pieces;
  for (const auto& s : edges) {
    const Vec2 a(s[0], s[1]), b(s[2], s[3]);
    const Vec2 ab = b - a;
    const double len2 = ab.squaredNorm();
    // Nearest point of the edge to the sensor; edges beyond the range shadow
    // nothing inside it.
    const double t = len2 > 0 ? std::clamp((e - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    if ((a + t * ab - e).norm() >= R) continue;
    const Vec2 ua = a - e, ub = b - e;
    const double cr = ua.x() * ub.y() - ua.y() * ub.x(), dt = ua.dot(ub);
    if (std::abs(cr) <= 1e-12 * ua.norm() * ub.norm()) continue;  // edge on a ray: no area
    if (std::atan2(std::abs(cr), dt) > 0.5 * M_PI) {
      // The bisecting direction u; the edge point on it.
      const Vec2 u = ua.normalized() + ub.normalized();
      const double den = u.x() * ab.y() - u.y() * ab.x();
      const double tt = (u.x() * (a - e).y() - u.y() * (a - e).x()) / -den;
      const Vec2 m = a + std::clamp(tt, 0.0, 1.0) * ab;
      pieces.push_back({a, m});
      pieces.push_back({m, b});
    } else {
      pieces.push_back({a, b});
    }
    far = std::max({far, ua.norm(), ub.norm()});
  }
  return pieces;
}

// Step 4: the visible road (what some sensor sees), and the part of the road
// in some sensor's range not visible (the memoryless baseline).
void PolygonOcclusion::visible_road(View& v, StepResult& res) {
  Geos& G = *g_;
  Geom road_in_range = G.intersection(G.road, v.disc);
  G.visible = G.intersection(road_in_range, v.seen);
  res.visible_area_m2 = G.area(G.visible);
  res.memoryless_occluded_area_m2 = std::max(0.0, G.area(road_in_range) - res.visible_area_m2);
}

// Step 5: the tracked occluded set per chain (without tracking: the road not
// seen), its union and areas. Without history a chain's set is what is not
// seen of it; off the update cadence it only loses what is seen.
void PolygonOcclusion::track_chains(int step, const View& v, StepResult& res) {
  Geos& G = *g_;
  const bool update = tracking_update_due(step);
  if (!cfg_.tracking) {
    G.occluded = G.difference(G.road, v.seen);
  } else {
    for (std::size_t i = 0; i < chains_.size(); ++i) {
      if (!initialised_) G.tracked[i] = G.difference(G.chain[i], v.seen);
      else if (!update) G.tracked[i] = G.difference(G.tracked[i], v.seen);
      else grow_tracked(i, v);
    }
    if (initialised_ && update && cfg_.reinit == "global" &&
        std::all_of(G.tracked.begin(), G.tracked.end(), [&](const Geom& t) { return G.is_empty(t); }))
      for (std::size_t i = 0; i < chains_.size(); ++i) G.tracked[i] = G.difference(G.chain[i], v.seen);
    initialised_ = true;
    std::vector<Geom> all;
    for (const Geom& t : G.tracked)
      if (!G.is_empty(t)) all.push_back(G.clone(t));
    G.occluded = G.union_all(std::move(all));
  }
  if (!cfg_.tracking) initialised_ = true;
  res.occluded_area_all_m2 = G.area(G.occluded);
  res.occluded_area_m2 = G.area(G.intersection(G.occluded, v.disc));
}

// Step 5, update: each occluded component of chain i grown by v * dt, clipped
// to the chain (walkable chains) or to the part downstream of its smallest s,
// with the inflow at the chain's open start (cfg_.inflow), minus what is
// seen; pieces of at most polygon_min_area_m2 dropped; the chain minus what
// is seen when nothing is left (cfg_.reinit "lanelet": per chain).
void PolygonOcclusion::grow_tracked(std::size_t i, const View& v) {
  Geos& G = *g_;
  const LaneChain& c = chains_[i];
  const double grow = c.speed_mps * dt_s_ * cfg_.update_every * cfg_.cadence_steps;
  std::vector<Geom> grown;
  for (Geom& piece : G.components(G.tracked[i])) {
    const Geos::ChainPos start = G.smallest_s(c, piece);
    Geom b = std::move(piece);
    if (grow > 0)
      b = G.check(GEOSBufferWithStyle_r(G.ctx, b.get(), grow, G.quad_segs, GEOSBUF_CAP_ROUND, GEOSBUF_JOIN_ROUND, 5.0),
                  "buffer");
    if (c.both_ways) grown.push_back(G.intersection(b, G.chain[i]));
    else grown.push_back(G.intersection(b, G.downstream(i, c, start)));
  }
  // Inflow: the chain's start, where it has no predecessor, is a source of
  // road users entering the map (its first rung grown by the same reach).
  const Lane& first = net_.lane(c.lanes.front());
  if (cfg_.inflow && first.predecessors.empty() && grow > 0) {
    const double hw = first.frame.half_width(0);
    Geom edge = G.line(first.frame.point(0, hw) - origin_, first.frame.point(0, -hw) - origin_);
    Geom strip =
        G.check(GEOSBufferWithStyle_r(G.ctx, edge.get(), grow, G.quad_segs, GEOSBUF_CAP_ROUND, GEOSBUF_JOIN_ROUND, 5.0),
                "buffer");
    grown.push_back(G.intersection(strip, G.chain[i]));
  }
  Geom next = G.difference(G.union_all(std::move(grown)), v.seen);
  std::vector<Geom> kept;
  for (Geom& p : G.components(next))
    if (G.area(p) > cfg_.polygon_min_area_m2) kept.push_back(std::move(p));
  // Re-initialisation per chain (the paper's lanes) with reinit "lanelet";
  // "global" is decided over all chains by track_chains.
  if (kept.empty() && cfg_.reinit == "lanelet") G.tracked[i] = G.difference(G.chain[i], v.seen);
  else G.tracked[i] = G.union_all(std::move(kept));
}

// Step 6: a target is visible when some part of its outline, nudged toward
// the sensor, lies in what the sensor sees within the buffered road.
void PolygonOcclusion::mark_visible_targets(const Vec2& e, const Outlines& targets, const View& v) {
  Geos& G = *g_;
  const GEOSPreparedGeometry* seen_prep = GEOSPrepare_r(G.ctx, v.seen.get());
  if (!seen_prep) throw InternalError("polygon variant: GEOS prepare failed: " + G.error);
  struct PreparedGuard {
    GEOSContextHandle_t ctx;
    const GEOSPreparedGeometry* p;
    ~PreparedGuard() { GEOSPreparedGeom_destroy_r(ctx, p); }
  } guard{G.ctx, seen_prep};
  auto nudge = [&](const Vec2& p) {
    const Vec2 d = e - p;
    const double n = d.norm();
    return n > kTargetNudgeM ? Vec2(p + kTargetNudgeM / n * d) : e;
  };
  auto sees = [&](const Geom& g) {
    if (GEOSPreparedIntersects_r(G.ctx, seen_prep, g.get()) != 1) return false;
    Geom part = G.intersection(g, v.seen, false);  // a line stays a line
    return GEOSPreparedIntersects_r(G.ctx, G.road_buffered_prep, part.get()) == 1;
  };
  for (const Segment& g : targets.segments) {
    if (already_visible(g.owner) || !usable(g)) continue;
    if (sees(G.line(nudge(Vec2(g.ax, g.ay)), nudge(Vec2(g.bx, g.by))))) mark_visible(g.owner);
  }
  const int cv = cfg_.polygon_circle_vertices;
  for (const Circle& c : targets.circles) {
    if (already_visible(c.owner) || !usable(c)) continue;
    std::vector<Vec2> circle;
    for (int j = 0; j < cv; ++j) {
      const double a = 2 * M_PI * j / cv;
      circle.push_back(nudge(Vec2(c.cx, c.cy) + static_cast<double>(c.radius_m) * Vec2(std::cos(a), std::sin(a))));
    }
    if (sees(G.polygon(circle))) mark_visible(c.owner);
  }
}

}  // namespace umbra
