#include "umbra/road_network.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <set>
#include <stdexcept>
#include <unordered_map>

#include <nanoflann.hpp>

#include "umbra/error.hpp"
#include "umbra/geometry.hpp"

namespace umbra {
namespace {
// Spacing of the centre-line samples that the spatial index holds, and of
constexpr double kSampleStepM = 0.5;
// Frames and the index hold a point every 0.5 m, so lengths bound memory and
// time: a two-point lanelet 1e8 m long (fuzzing found it) would need 2e8 of
// them. Real lanelets are below 1 km and real maps below a few hundred km.
constexpr double kMaxLaneletLengthM = 10'000.0;
constexpr double kMaxTotalLengthM = 2'000'000.0;
}  // namespace

// nanoflann adaptor over centre-line samples: the points live here, no copies
// are made by the tree.
struct RoadNetwork::Index {
  struct Cloud {
    std::vector<Vec2> pts;
    std::vector<int> lane;
    std::size_t kdtree_get_point_count() const { return pts.size(); }
    double kdtree_get_pt(std::size_t i, std::size_t dim) const { return pts[i][static_cast<int>(dim)]; }
    template <class B>
    bool kdtree_get_bbox(B&) const {
      return false;
    }
  };
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Cloud>, Cloud, 2, std::size_t>;
  Cloud cloud;
  double search_radius_m = 0;  // farthest a lanelet point can be from its nearest sample
  std::unique_ptr<Tree> tree;
  std::unordered_map<Id, int> by_id;
};

RoadNetwork::~RoadNetwork() = default;
RoadNetwork::RoadNetwork(RoadNetwork&&) noexcept = default;
RoadNetwork& RoadNetwork::operator=(RoadNetwork&&) noexcept = default;

bool Lane::contains(const Vec2& p) const { return box.contains(p) && polygon_index.contains(p); }
bool Lane::has_type(LaneletType t) const { return std::find(types.begin(), types.end(), t) != types.end(); }

namespace {
// Lengths bound memory and time (kMaxLaneletLengthM, kMaxTotalLengthM).
void check_lengths(const Scenario& sc) {
  double total_m = 0;
  for (const Lanelet& l : sc.lanelets) {
    const double len = std::max(polyline_length(l.left_bound), polyline_length(l.right_bound));
    if (len > kMaxLaneletLengthM)
      throw InputError(sc.file, l.line,
                       "lanelet " + std::to_string(l.id) + " is " + std::to_string(len) +
                           " m long, beyond the limit of " + std::to_string(kMaxLaneletLengthM) + " m");
    total_m += len;
    if (total_m > kMaxTotalLengthM)
      throw InputError(
          sc.file, l.line,
          "the lanelets are more than " + std::to_string(kMaxTotalLengthM) + " m long in all, beyond the limit");
  }
}

// The frame joins points at equal arc-length fractions of both bounds (see
// LaneFrame); a lanelet without length or width has none.
LaneFrame lane_frame(const Scenario& sc, const Lanelet& l) {
  LaneFrame frame;
  try {
    frame = LaneFrame(l.left_bound, l.right_bound);
  } catch (const std::invalid_argument&) {
    throw InputError(sc.file, l.line,
                     "lanelet " + std::to_string(l.id) + " is degenerate: its centre line has zero length");
  }
  double max_w = 0;
  for (double s = 0; s <= frame.length(); s += kSampleStepM) max_w = std::max(max_w, frame.half_width(s));
  max_w = std::max(max_w, frame.half_width(frame.length()));
  if (max_w < 1e-3) throw InputError(sc.file, l.line, "lanelet " + std::to_string(l.id) + " is degenerate: zero width");
  return frame;
}

void set_polygon_and_box(const Lanelet& l, Lane& lane) {
  lane.polygon = l.left_bound;
  lane.polygon.insert(lane.polygon.end(), l.right_bound.rbegin(), l.right_bound.rend());
  lane.polygon_index = BandedPolygon(lane.polygon);
  lane.box.lo = lane.box.hi = lane.polygon.front();
  for (const Vec2& p : lane.polygon) {
    lane.box.lo = lane.box.lo.cwiseMin(p);
    lane.box.hi = lane.box.hi.cwiseMax(p);
  }
}
}  // namespace

RoadNetwork::RoadNetwork(const Scenario& sc) : index_(std::make_unique<Index>()) {
  lanes_.reserve(sc.lanelets.size());
  for (std::size_t i = 0; i < sc.lanelets.size(); ++i) index_->by_id.emplace(sc.lanelets[i].id, static_cast<int>(i));
  check_lengths(sc);
  bounds_.lo = Vec2::Constant(std::numeric_limits<double>::infinity());
  bounds_.hi = -bounds_.lo;
  for (std::size_t i = 0; i < sc.lanelets.size(); ++i) {
    lanes_.push_back(make_lane(sc, i));
    bounds_.lo = bounds_.lo.cwiseMin(lanes_.back().box.lo);
    bounds_.hi = bounds_.hi.cwiseMax(lanes_.back().box.hi);
  }
  make_links_symmetric();
  if (lanes_.empty()) bounds_ = Box2{};
  build_index();
}

Lane RoadNetwork::make_lane(const Scenario& sc, std::size_t i) {
  const Lanelet& l = sc.lanelets[i];
  Lane lane;
  lane.id = l.id;
  lane.index = static_cast<int>(i);
  lane.types = l.types;
  lane.walkable = l.walkable();
  lane.speed_limit_mps = l.speed_limit_mps;
  lane.frame = lane_frame(sc, l);
  if (!lane.frame.one_to_one())
    warnings_.push_back(InputError::format(sc.file, l.line,
                                           "lanelet " + std::to_string(l.id) + ": bounds fold back or cross in " +
                                               std::to_string(lane.frame.folded_segments()) + " place(s)"));
  set_polygon_and_box(l, lane);
  auto idx = [&](Id id) { return index_->by_id.at(id); };
  for (Id s : l.successors) lane.successors.push_back(idx(s));
  for (Id p : l.predecessors) lane.predecessors.push_back(idx(p));
  if (l.adjacent_left) {
    lane.left = idx(l.adjacent_left->id);
    lane.left_same_direction = l.adjacent_left->same_direction;
  }
  if (l.adjacent_right) {
    lane.right = idx(l.adjacent_right->id);
    lane.right_same_direction = l.adjacent_right->same_direction;
  }
  return lane;
}

// Files often list a link on one side only: make successor/predecessor
// symmetric so the graph can be walked both ways.
void RoadNetwork::make_links_symmetric() {
  for (Lane& a : lanes_) {
    for (int s : a.successors) {
      auto& p = lanes_[static_cast<std::size_t>(s)].predecessors;
      if (std::find(p.begin(), p.end(), a.index) == p.end()) p.push_back(a.index);
    }
  }
  for (Lane& a : lanes_) {
    for (int p : a.predecessors) {
      auto& s = lanes_[static_cast<std::size_t>(p)].successors;
      if (std::find(s.begin(), s.end(), a.index) == s.end()) s.push_back(a.index);
    }
  }
  for (Lane& a : lanes_) {
    std::sort(a.successors.begin(), a.successors.end());
    std::sort(a.predecessors.begin(), a.predecessors.end());
  }
}

// Spatial index over centre-line samples every kSampleStepM.
void RoadNetwork::build_index() {
  double max_half_width = 0;
  for (const Lane& lane : lanes_) {
    // The half width interpolates the half rungs linearly, so its maximum is
    // at a vertex (a norm of a convex combination is at most the larger
    // norm): O(vertices), where projecting every sample was O(samples x vertices).
    for (double s : lane.frame.arc_lengths()) max_half_width = std::max(max_half_width, lane.frame.half_width(s));
    for (const Vec2& p : densify(lane.frame.centre(), kSampleStepM)) {
      index_->cloud.pts.push_back(p);
      index_->cloud.lane.push_back(lane.index);
    }
  }
  index_->search_radius_m = max_half_width + kSampleStepM;
  index_->tree = std::make_unique<Index::Tree>(2, index_->cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  index_->tree->buildIndex();
}

std::optional<int> RoadNetwork::index_of(Id id) const {
  auto it = index_->by_id.find(id);
  if (it == index_->by_id.end()) return std::nullopt;
  return it->second;
}

std::vector<int> RoadNetwork::lanes_at(const Vec2& p) const {
  LaneQuery q;
  const std::span<const int> in = lanes_at(p, q);
  return {in.begin(), in.end()};
}

RoadNetwork::LaneQuery RoadNetwork::make_lane_query() const {
  LaneQuery q;
  q.hits.reserve(index_->cloud.pts.size());
  q.candidates.reserve(index_->cloud.pts.size());
  q.lanes.reserve(lanes_.size());
  return q;
}

std::span<const int> RoadNetwork::lanes_at(const Vec2& p, LaneQuery& q) const {
  q.lanes.clear();
  if (lanes_.empty()) return q.lanes;
  const double at[2] = {p.x(), p.y()};
  const double r = index_->search_radius_m;
  index_->tree->radiusSearch(at, r * r, q.hits, nanoflann::SearchParams(32, 0, false));
  q.candidates.clear();
  for (const auto& h : q.hits) q.candidates.push_back(index_->cloud.lane[h.first]);
  std::sort(q.candidates.begin(), q.candidates.end());
  q.candidates.erase(std::unique(q.candidates.begin(), q.candidates.end()), q.candidates.end());
  for (int c : q.candidates)
    if (lanes_[static_cast<std::size_t>(c)].contains(p)) q.lanes.push_back(c);
  return q.lanes;
}

std::optional<int> RoadNetwork::nearest_lane(const Vec2& p, double max_distance_m) const {
  if (lanes_.empty()) return std::nullopt;
  auto inside = lanes_at(p);
  if (!inside.empty()) return inside.front();
  std::size_t idx = 0;
  double d2 = 0;
  const double q[2] = {p.x(), p.y()};
  if (index_->tree->knnSearch(q, 1, &idx, &d2) == 0) return std::nullopt;
  if (std::sqrt(d2) > max_distance_m) return std::nullopt;
  return index_->cloud.lane[idx];
}

}  // namespace umbra
