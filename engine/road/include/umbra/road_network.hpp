// The road network: lanelets as a graph (successors, predecessors, same- and
// opposite-direction neighbours) with one curvilinear frame per lanelet, and
// spatial queries (which lanelets hold a point, which is nearest).
#pragma once

#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "umbra/curvilinear_frame.hpp"
#include "umbra/geometry.hpp"
#include "umbra/lane_frame.hpp"
#include "umbra/scenario.hpp"

namespace umbra {

struct Box2 {
  Vec2 lo{0, 0}, hi{0, 0};
  bool contains(const Vec2& p) const {
    return p.x() >= lo.x() && p.x() <= hi.x() && p.y() >= lo.y() && p.y() <= hi.y();
  }
};

// One lanelet of the network. Indices (not ids) link lanes; -1 means none.
struct Lane {
  Id id = 0;
  int index = 0;
  std::vector<LaneletType> types;
  bool walkable = false;  // sidewalk or crosswalk: both directions
  std::optional<double> speed_limit_mps;
  LaneFrame frame;            // ruled between the bounds, d > 0 to the left
  std::vector<Vec2> polygon;  // left bound, then right bound reversed
  Box2 box;
  BandedPolygon polygon_index;  // of `polygon`, for contains()
  std::vector<int> successors, predecessors;
  int left = -1, right = -1;  // adjacent lanes
  bool left_same_direction = true, right_same_direction = true;
  double length() const { return frame.length(); }
  // Offset of either bound from the centre line (the centre is the rung's
  // midpoint, so both bounds lie half the lane width away).
  double half_width(double s) const { return frame.half_width(s); }
  bool contains(const Vec2& p) const;  // point in the lanelet polygon
  bool has_type(LaneletType t) const;
};

class RoadNetwork {
 public:
  // Throws InputError (scenario file and the lanelet's line) for lanelets whose
  // geometry cannot form a frame (zero length, zero width everywhere), and
  // for lanelets longer than 10 km or 2,000 km of lanelets in all (memory).
  explicit RoadNetwork(const Scenario& scenario);
  ~RoadNetwork();
  RoadNetwork(RoadNetwork&&) noexcept;
  RoadNetwork& operator=(RoadNetwork&&) noexcept;

  std::size_t size() const { return lanes_.size(); }
  const Lane& lane(int index) const { return lanes_[static_cast<std::size_t>(index)]; }
  const std::vector<Lane>& lanes() const { return lanes_; }
  std::optional<int> index_of(Id id) const;
  Box2 bounds() const { return bounds_; }
  // Geometry that is usable but suspect ("FILE:LINE: what"), e.g. folded bounds.
  const std::vector<std::string>& warnings() const { return warnings_; }

  // Lanes whose polygon holds p, in index order. O(log n + k) via the index.
  std::vector<int> lanes_at(const Vec2& p) const;
  // The same into caller-owned buffers: once they have grown to the
  // network's working size a query allocates nothing (a planning cycle's
  // road checks). The span lives until the next query with `q`.
  struct LaneQuery {
    std::vector<std::pair<std::size_t, double>> hits;
    std::vector<int> candidates, lanes;
  };
  std::span<const int> lanes_at(const Vec2& p, LaneQuery& q) const;
  // Buffers sized for the largest answer this network can give (every
  // indexed centre-line point, every lane): queries with them never allocate.
  LaneQuery make_lane_query() const;
  // The lane whose centre line passes nearest to p (within max_distance_m).
  std::optional<int> nearest_lane(const Vec2& p, double max_distance_m = 1e9) const;

 private:
  struct Index;
  // Construction steps: one lane from its lanelet (frame, polygon, links by
  // index), links made symmetric, the spatial index.
  Lane make_lane(const Scenario& sc, std::size_t i);
  void make_links_symmetric();
  void build_index();
  std::vector<Lane> lanes_;
  Box2 bounds_;
  std::vector<std::string> warnings_;
  std::unique_ptr<Index> index_;
};

}  // namespace umbra
