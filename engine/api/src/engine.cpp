// The embedding facade: GridOcclusion + SafetyModule fed with caller-supplied
// boxes, and helpers to build road networks and occluders in code.
#include "umbra/engine.hpp"

#include <bit>
#include <cmath>
#include <stdexcept>
#include <unordered_set>

#include "umbra/error.hpp"

namespace umbra {

RoadNetwork road_network_from_lanelets(std::vector<Lanelet> lanelets, const std::string& name) {
  // RoadNetwork trusts its input to link only existing ids (the reader checks
  // that); code-built lanelets get the same checks here, with a message.
  std::unordered_set<Id> ids;
  for (const Lanelet& l : lanelets)
    if (!ids.insert(l.id).second) throw InputError(name, 0, "lanelet id " + std::to_string(l.id) + " is used twice");
  auto check = [&](const Lanelet& l, Id ref, const char* what) {
    if (!ids.count(ref))
      throw InputError(
          name, 0, "lanelet " + std::to_string(l.id) + ": " + what + " " + std::to_string(ref) + " is not a lanelet");
  };
  for (const Lanelet& l : lanelets) {
    if (l.left_bound.size() < 2 || l.right_bound.size() < 2)
      throw InputError(name, 0, "lanelet " + std::to_string(l.id) + ": each bound needs at least 2 points");
    for (const auto* b : {&l.left_bound, &l.right_bound})
      for (const Vec2& p : *b)
        if (!std::isfinite(p.x()) || !std::isfinite(p.y()))
          throw InputError(name, 0, "lanelet " + std::to_string(l.id) + ": a bound point is not finite");
    for (Id s : l.successors) check(l, s, "successor");
    for (Id p : l.predecessors) check(l, p, "predecessor");
    if (l.adjacent_left) check(l, l.adjacent_left->id, "left neighbour");
    if (l.adjacent_right) check(l, l.adjacent_right->id, "right neighbour");
  }
  Scenario sc;
  sc.file = name;
  sc.lanelets = std::move(lanelets);
  return RoadNetwork(sc);
}

Engine::Engine(const RoadNetwork& net, const EngineConfig& cfg, double dt_s, std::size_t max_obstacles)
    : grid_(net, cfg, dt_s), safety_(grid_, cfg.safety, dt_s, max_obstacles), dt_s_(dt_s) {
  grid_.set_obstacle_capacity(max_obstacles);
  // Four edges per box, for the occluders and the visibility targets.
  occ_.reserve(4 * max_obstacles, 0);
  targets_.reserve(4 * max_obstacles, 0);
  obs_.resize(max_obstacles);
}

void Engine::set_reference(const CurvilinearFrame& path, const std::vector<int>& route_lanes) {
  safety_.set_reference(path, route_lanes);
}

void Engine::set_static_segments(std::vector<std::array<Vec2, 2>> segments) {
  static_ = std::move(segments);
  push_static_segments();
}

void Engine::set_occupancy_grid(std::span<const std::int8_t> cells, int width, int height, double resolution_m,
                                Vec2 origin, double yaw_rad, int occupied_threshold) {
  grid_static_ = occupancy_grid_segments(cells, width, height, resolution_m, origin, yaw_rad, occupied_threshold);
  push_static_segments();
}

// The model holds one list: both sources, the caller's first.
void Engine::push_static_segments() {
  std::vector<std::array<Vec2, 2>> all;
  all.reserve(static_.size() + grid_static_.size());
  all.insert(all.end(), static_.begin(), static_.end());
  all.insert(all.end(), grid_static_.begin(), grid_static_.end());
  grid_.set_static_segments(all);
}

const StepResult& Engine::step(int step, const EgoState& ego, std::span<const Observation> obstacles) {
  if (obstacles.size() > obs_.size())
    throw std::length_error("step: " + std::to_string(obstacles.size()) +
                            " obstacles, more than max_obstacles = " + std::to_string(obs_.size()));
  occ_.clear();
  targets_.clear();
  const Vec2 origin = grid_.origin();
  const bool bicycles_occlude = grid_.config().bicycles_occlude;
  for (const Observation& ob : obstacles) {
    if (ob.slot < 0 || static_cast<std::size_t>(ob.slot) >= obs_.size())
      throw std::length_error("step: obstacle slot " + std::to_string(ob.slot) + " outside [0, " +
                              std::to_string(obs_.size()) + ")");
    // A box with a value that is not finite bounds no region: leave it out
    // (the engine would ignore its edges anyway).
    if (!std::isfinite(ob.position.x()) || !std::isfinite(ob.position.y()) || !std::isfinite(ob.orientation_rad) ||
        !std::isfinite(ob.length_m) || !std::isfinite(ob.width_m))
      continue;
    const auto owner = static_cast<std::int32_t>(ob.slot);
    if (bicycles_occlude || ob.type != AgentType::Bicycle)
      add_box(occ_, origin, ob.position, ob.orientation_rad, ob.length_m, ob.width_m, owner);
    add_box(targets_, origin, ob.position, ob.orientation_rad, ob.length_m, ob.width_m, owner);
  }
  result_ = grid_.step(step, ego, occ_, targets_);
  const std::vector<char>& seen = grid_.visible_obstacle();
  obs_count_ = obstacles.size();
  for (std::size_t i = 0; i < obs_count_; ++i) {
    obs_[i] = obstacles[i];
    obs_[i].visible = seen[static_cast<std::size_t>(obs_[i].slot)] != 0;
  }
  safety_.update(step, ego, observations());
  return result_;
}

void Engine::cells(Cells which, std::vector<std::uint32_t>& out) const {
  out.clear();
  const std::span<const std::uint64_t> bits = which == Cells::Visible ? grid_.visible_bits() : grid_.occluded_bits();
  const std::span<const std::uint64_t> valid = grid_.valid_bits();
  for (const LaneGrid& g : grid_.grids()) {
    for (int r = 0; r < g.rows; ++r) {
      const std::size_t w0 = g.word0 + static_cast<std::size_t>(r) * static_cast<std::size_t>(g.words);
      for (int w = 0; w < g.words; ++w) {
        std::uint64_t b = bits[w0 + static_cast<std::size_t>(w)] & valid[w0 + static_cast<std::size_t>(w)];
        while (b) {
          const int c = 64 * w + std::countr_zero(b);
          b &= b - 1;
          out.push_back(static_cast<std::uint32_t>(
              g.cell0 + static_cast<std::size_t>(r) * static_cast<std::size_t>(g.cols) + static_cast<std::size_t>(c)));
        }
      }
    }
  }
}

}  // namespace umbra
