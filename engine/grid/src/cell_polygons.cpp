#include "umbra/cell_polygons.hpp"

namespace umbra {

namespace {

// Runs of cells where `in` holds, merged into strips along each lanelet.
template <class In>
std::vector<std::vector<Vec2>> cell_polygons(const GridOcclusion& eng, In in) {
  std::vector<std::vector<Vec2>> out;
  struct Strip {
    int c0, c1, r0, r1;
  };
  for (const LaneGrid& g : eng.grids()) {
    auto flush = [&](const Strip& s) {
      std::vector<Vec2> ring;
      for (int r = s.r0; r <= s.r1; ++r) ring.push_back(eng.cell_corners(g, r, s.c0)[0]);
      ring.push_back(eng.cell_corners(g, s.r1, s.c0)[1]);
      ring.push_back(eng.cell_corners(g, s.r1, s.c1)[2]);
      for (int r = s.r1; r >= s.r0; --r) ring.push_back(eng.cell_corners(g, r, s.c1)[3]);
      out.push_back(std::move(ring));
    };
    std::vector<Strip> open, next;
    for (int r = 0; r < g.rows; ++r) {
      next.clear();
      for (int c = 0; c < g.cols;) {
        if (!in(g, r, c)) {
          ++c;
          continue;
        }
        int c1 = c;
        while (c1 + 1 < g.cols && in(g, r, c1 + 1)) ++c1;
        Strip s{c, c1, r, r};
        for (Strip& o : open)
          if (o.c0 == c && o.c1 == c1 && o.r1 == r - 1) {
            s.r0 = o.r0;
            o.r1 = -1;  // continued
          }
        next.push_back(s);
        c = c1 + 1;
      }
      for (const Strip& o : open)
        if (o.r1 >= 0) flush(o);
      std::swap(open, next);
    }
    for (const Strip& o : open) flush(o);
  }
  return out;
}

}  // namespace

std::vector<std::vector<Vec2>> visible_cell_polygons(const GridOcclusion& eng) {
  return cell_polygons(eng, [&](const LaneGrid& g, int r, int c) { return eng.visible(g, r, c); });
}

std::vector<std::vector<Vec2>> occluded_cell_polygons(const GridOcclusion& eng) {
  return cell_polygons(eng, [&](const LaneGrid& g, int r, int c) { return eng.occluded(g, r, c); });
}

}  // namespace umbra
