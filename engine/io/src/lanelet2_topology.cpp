// Lanelet2 reader: connectivity the way Lanelet2's routing graph derives it
// from geometry, since the file has no explicit links. B succeeds A when
// both of A's bounds end where B's begin (the same nodes, or points within
// the tolerance when the maps repeat nodes); neighbours share a bound: a
// same-direction left neighbour has A's left bound as its right bound, an
// opposite one has A's left bound, reversed, as its own left bound.
#include <algorithm>
#include <cmath>
#include <map>
#include <unordered_map>

#include "lanelet2_internal.hpp"

namespace umbra::l2 {
namespace {

using Key = std::pair<Id, Id>;  // (left node, right node) at one end

struct KeyHash {
  std::size_t operator()(const Key& k) const { return std::hash<Id>()(k.first) * 1000003u ^ std::hash<Id>()(k.second); }
};

// Cells of tolerance size over the start points, for the coordinate fallback.
class StartGrid {
 public:
  StartGrid(const std::vector<Lanelet>& ls, double cell_m) : cell_(std::max(cell_m, 1e-6)) {
    for (std::size_t i = 0; i < ls.size(); ++i) cells_[cell(ls[i].left_bound.front())].push_back(i);
  }
  template <class F>
  void near(const Vec2& p, F&& f) const {
    const auto [cx, cy] = cell(p);
    for (long dx = -1; dx <= 1; ++dx)
      for (long dy = -1; dy <= 1; ++dy) {
        auto it = cells_.find({cx + dx, cy + dy});
        if (it != cells_.end())
          for (std::size_t j : it->second) f(j);
      }
  }

 private:
  std::pair<long, long> cell(const Vec2& p) const {
    return {static_cast<long>(std::floor(p.x() / cell_)), static_cast<long>(std::floor(p.y() / cell_))};
  }
  double cell_;
  std::map<std::pair<long, long>, std::vector<std::size_t>> cells_;
};

void add_successor(std::vector<Lanelet>& ls, std::size_t a, std::size_t b) {
  if (a == b || std::find(ls[a].successors.begin(), ls[a].successors.end(), ls[b].id) != ls[a].successors.end()) return;
  ls[a].successors.push_back(ls[b].id);
  ls[b].predecessors.push_back(ls[a].id);
}

void link_successors(std::vector<Lanelet>& ls, const std::vector<std::vector<Id>>& left,
                     const std::vector<std::vector<Id>>& right, double tol) {
  std::unordered_map<Key, std::vector<std::size_t>, KeyHash> starts;
  for (std::size_t i = 0; i < ls.size(); ++i) starts[{left[i].front(), right[i].front()}].push_back(i);
  const StartGrid grid(ls, tol);
  for (std::size_t a = 0; a < ls.size(); ++a) {
    auto it = starts.find({left[a].back(), right[a].back()});
    if (it != starts.end())
      for (std::size_t b : it->second) add_successor(ls, a, b);
    grid.near(ls[a].left_bound.back(), [&](std::size_t b) {
      if ((ls[b].left_bound.front() - ls[a].left_bound.back()).norm() <= tol &&
          (ls[b].right_bound.front() - ls[a].right_bound.back()).norm() <= tol)
        add_successor(ls, a, b);
    });
  }
}

using Seq = std::vector<Id>;
struct Uses {
  std::vector<std::size_t> as_left, as_right;  // lanelets with this node sequence as that bound
};

void set_neighbour(std::optional<LaneletRef>& slot, Id id, bool same) {
  if (!slot) slot = LaneletRef{id, same};
}

void link_neighbours(std::vector<Lanelet>& ls, const std::vector<Seq>& left, const std::vector<Seq>& right) {
  std::map<Seq, Uses> uses;
  for (std::size_t i = 0; i < ls.size(); ++i) {
    uses[left[i]].as_left.push_back(i);
    uses[right[i]].as_right.push_back(i);
  }
  auto find = [&](const Seq& s) -> const Uses* {
    auto it = uses.find(s);
    return it == uses.end() ? nullptr : &it->second;
  };
  for (std::size_t a = 0; a < ls.size(); ++a) {
    const Seq left_rev(left[a].rbegin(), left[a].rend()), right_rev(right[a].rbegin(), right[a].rend());
    if (const Uses* u = find(left[a]))
      for (std::size_t b : u->as_right)
        if (b != a) set_neighbour(ls[a].adjacent_left, ls[b].id, true);
    if (const Uses* u = find(left_rev))
      for (std::size_t b : u->as_left)
        if (b != a) set_neighbour(ls[a].adjacent_left, ls[b].id, false);
    if (const Uses* u = find(right[a]))
      for (std::size_t b : u->as_left)
        if (b != a) set_neighbour(ls[a].adjacent_right, ls[b].id, true);
    if (const Uses* u = find(right_rev))
      for (std::size_t b : u->as_right)
        if (b != a) set_neighbour(ls[a].adjacent_right, ls[b].id, false);
  }
}

}  // namespace

void link_lanelets(std::vector<Lanelet>& lanelets, const std::vector<std::vector<Id>>& left,
                   const std::vector<std::vector<Id>>& right, double tolerance_m) {
  link_successors(lanelets, left, right, tolerance_m);
  link_neighbours(lanelets, left, right);
}

}  // namespace umbra::l2
