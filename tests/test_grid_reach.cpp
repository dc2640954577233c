// The grid's disc tracking model (tracking_model "disc"): closed-form growth,
// joins, inflow, re-initialisation, and containment of an independent
// continuous oracle on random lane graphs (docs/occlusion-tracking.md).
#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "model_rig.hpp"
#include "umbra/commonroad.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/replay.hpp"

namespace umbra {
namespace {

// An axis-aligned lanelet x in [x0, x1], y in [y0, y1] (left bound at y1),
// driving towards +x.
struct Rect {
  double x0, x1, y0, y1;
  std::string type = "urban";
  std::vector<int> succ;
};

std::string pt(double a, double b) {
  return "<point><x>" + std::to_string(a) + "</x><y>" + std::to_string(b) + "</y></point>";
}

// A CommonRoad file of the lanelets (ids 1..n), their successors and
// predecessors, and static boxes {cx, cy, length, width}.
std::string scenario_xml(const std::vector<Rect>& lanes, const std::vector<std::array<double, 4>>& boxes) {
  std::string x = "<?xml version=\"1.0\"?>\n<commonRoad timeStepSize=\"0.1\" commonRoadVersion=\"2020a\">\n";
  for (std::size_t i = 0; i < lanes.size(); ++i) {
    const Rect& l = lanes[i];
    x += "<lanelet id=\"" + std::to_string(i + 1) + "\"><leftBound>" + pt(l.x0, l.y1) + pt(l.x1, l.y1) +
         "</leftBound><rightBound>" + pt(l.x0, l.y0) + pt(l.x1, l.y0) + "</rightBound>";
    for (std::size_t j = 0; j < lanes.size(); ++j)
      for (int s : lanes[j].succ)
        if (s == static_cast<int>(i)) x += "<predecessor ref=\"" + std::to_string(j + 1) + "\"/>";
    for (int s : l.succ) x += "<successor ref=\"" + std::to_string(s + 1) + "\"/>";
    x += "<laneletType>" + l.type + "</laneletType></lanelet>\n";
  }
  int oid = 100;
  for (const auto& b : boxes)
    x += "<staticObstacle id=\"" + std::to_string(oid++) + "\"><type>parkedVehicle</type><shape><rectangle><length>" +
         std::to_string(b[2]) + "</length><width>" + std::to_string(b[3]) +
         "</width></rectangle></shape><initialState><position>" + pt(b[0], b[1]) +
         "</position><orientation><exact>0</exact></orientation><time><exact>0</exact></time></initialState>"
         "</staticObstacle>\n";
  return x + "</commonRoad>\n";
}

struct Rig : test::ModelRig<GridOcclusion> {
  using ModelRig::ModelRig;
  // The cell of lane i holding world point (x, y) of an axis-aligned lanelet.
  std::pair<int, int> cell(const Rect& l, std::size_t i, double x, double y) const {
    const LaneGrid& g = eng->grids()[i];
    const int r = std::clamp(static_cast<int>((x - l.x0) / g.ds_m), 0, g.rows - 1);
    const int c = std::clamp(static_cast<int>((y - l.y0) / (l.y1 - l.y0) * g.cols), 0, g.cols - 1);
    return {r, c};
  }
  bool occluded_at(const Rect& l, std::size_t i, double x, double y) const {
    auto [r, c] = cell(l, i, x, y);
    return eng->occluded(eng->grids()[i], r, c);
  }
};

EngineConfig quiet_config() {
  EngineConfig cfg;
  cfg.sensor_range_m = 1000;
  cfg.inflow = false;
  cfg.reinit = "none";
  return cfg;
}

// A 1 x 1 m box against the left bound of a 20 m wide lane, seen from far
// below: its footprint is the only hidden place. Then nothing is seen, and
// the seed grows by v * dt per update: forward and sideways on a road (a
// half disc), every way on a sidewalk. Checked for N up to 40 updates:
// every point of the continuous set lies in an occluded cell (containment),
// and no occluded cell lies more than one cell plus the chamfer margin
// beyond it (no drift).
void check_seed_growth(const std::string& type, double speed, bool both_ways) {
  EngineConfig cfg = quiet_config();
  const Rect lane{-100, 100, -10, 10, type, {}};
  Rig rig(scenario_xml({lane}, {{0, 9.5, 1, 1}}), cfg);
  rig.step(0, {0, -9.9});
  const LaneGrid& g = rig.eng->grids()[0];
  // Distance from a point to the seed square [-0.5, 0.5] x [9, 10].
  auto dist = [&](double x, double y) {
    double dx = 1e9;  // behind the seed on a road: out of reach
    if (both_ways || x >= -0.5) dx = std::max({-0.5 - x, 0.0, x - 0.5});
    const double dy = std::max(9.0 - y, 0.0);
    return std::hypot(dx, dy);
  };
  const double cell = cfg.resolution_m, margin = 1.03;
  for (int n = 1; n <= 40; ++n) {
    rig.step(n, {0, -5000}, false);
    const double R = n * speed * 0.1;
    for (int r = 0; r < g.rows; ++r)
      for (int c = 0; c < g.cols; ++c) {
        const double x = -100 + (r + 0.5) * g.ds_m, y = -10 + (c + 0.5) * 20.0 / g.cols;
        const double d = dist(x, y);
        const bool occ = rig.eng->occluded(g, r, c);
        if (d <= R) {
          ASSERT_TRUE(occ) << type << ": centre (" << x << ", " << y << ") at " << d << " m, R " << R;
        } else if (d > margin * R + cell) {
          ASSERT_FALSE(occ) << type << ": (" << x << ", " << y << ") at " << d << " m, R " << R;
        }
      }
  }
}

TEST(GridReach, SeedGrowsToAHalfDiscOnARoadWithoutDrift) { check_seed_growth("urban", 20.0 / 3.6, false); }
TEST(GridReach, SeedGrowsToADiscOnASidewalk) { check_seed_growth("sidewalk", 1.5, true); }

// Lanelets shorter than one update's travel: budgets cross several joins in
// one update (a chain of 0.3 m lanelets, 5.56 m/s * 0.3 s = 1.67 m).
TEST(GridReach, OneUpdateCrossesSeveralShortLanelets) {
  EngineConfig cfg = quiet_config();
  cfg.update_every = 3;
  std::vector<Rect> lanes{{-50, 0, -2, 2, "urban", {1}}};
  for (int k = 0; k < 6; ++k) lanes.push_back({0.3 * k, 0.3 * (k + 1), -2, 2, "urban", {k + 2}});
  lanes.back().succ = {7};
  lanes.push_back({1.8, 50, -2, 2, "urban", {}});
  // Seen from far: everything hidden at step 0; then the ego sits on the
  // short lanelets and sees all but the first lanelet (behind a wall).
  Rig rig(scenario_xml(lanes, {{-1, 0, 0.5, 4}}), cfg);
  rig.step(0, {0.9, 0});  // hidden: the first lanelet (behind the box)
  for (std::size_t i = 1; i < lanes.size(); ++i)
    EXPECT_FALSE(rig.occluded_at(lanes[i], i, 0.5 * (lanes[i].x0 + std::min(lanes[i].x1, 5.0)), 0)) << i;
  rig.step(1, {0, -5000}, false);
  rig.step(2, {0, -5000}, false);
  rig.step(3, {0, -5000}, false);  // the update: 1.67 m of travel from x = -1.5
  // The box's far side is at x = -0.75: reach to x >= -0.75 + 1.67 = 0.92.
  for (double x = 0.05; x < 0.7; x += 0.1) {
    std::size_t i = 1;
    while (i < lanes.size() && !(x >= lanes[i].x0 && x < lanes[i].x1)) ++i;
    EXPECT_TRUE(rig.occluded_at(lanes[i], i, x, 0)) << "x " << x;
  }
}

// A join of a 3 m lanelet into a 6 m one centred 1.5 m higher: a hidden
// strip along the narrow lane's right bound enters the wide lane at the same
// height (rows by lateral position, not by width fraction).
TEST(GridReach, JoinsMapRowsByLateralPosition) {
  EngineConfig cfg = quiet_config();
  const std::vector<Rect> lanes{{-30, 0, -1.5, 1.5, "urban", {1}}, {0, 30, -1.5, 4.5, "urban", {}}};
  // A long wall along the narrow lane's left part hides a strip y in [-1.5, -0.5].
  Rig rig(scenario_xml(lanes, {{-15, -1.0, 30, 1.0}}), cfg);
  rig.step(0, {-15, 1.2});
  EXPECT_TRUE(rig.occluded_at(lanes[0], 0, -1, -1.0));
  for (int n = 1; n <= 5; ++n) rig.step(n, {0, -5000}, false);
  // 5 updates: 2.78 m forward, and at most that far sideways.
  EXPECT_TRUE(rig.occluded_at(lanes[1], 1, 1.5, -1.0));
  EXPECT_TRUE(rig.occluded_at(lanes[1], 1, 1.0, 0.5));
  EXPECT_FALSE(rig.occluded_at(lanes[1], 1, 1.0, 3.5));  // 4.5 m above the strip
}

// Inflow: a lanelet without predecessor is entered at its start again at
// every step unless the start is seen; with inflow off it stays clear.
TEST(GridReach, InflowReentersMapEdgesUnlessSeen) {
  for (bool inflow : {true, false}) {
    EngineConfig cfg;
    cfg.sensor_range_m = 30;
    cfg.inflow = inflow;
    cfg.reinit = "none";
    const Rect lane{0, 100, -2, 2, "urban", {}};
    Rig rig(scenario_xml({lane}, {}), cfg);
    rig.step(0, {10, 0});  // sees x in [0, 40]
    EXPECT_FALSE(rig.occluded_at(lane, 0, 0.1, 0));
    rig.step(1, {10, 0});
    EXPECT_FALSE(rig.occluded_at(lane, 0, 0.1, 0)) << "seen now";
    for (int n = 2; n <= 6; ++n) rig.step(n, {80, 0});  // sees x in [50, 100]
    EXPECT_EQ(rig.occluded_at(lane, 0, 0.1, 0), inflow);
    EXPECT_EQ(rig.occluded_at(lane, 0, 2.0, 0), inflow) << "4 updates of 0.56 m from the edge";
    EXPECT_FALSE(rig.occluded_at(lane, 0, 4.0, 0));
  }
}

// Re-initialisation: a lanelet seen empty whole, then out of sight, starts
// again from "not visible" ("lanelet", the paper's), or stays clear ("none").
TEST(GridReach, EmptyLaneletReinitialisesPerLanelet) {
  for (std::string mode : {"lanelet", "none"}) {
    EngineConfig cfg;
    cfg.sensor_range_m = 1000;
    cfg.inflow = false;
    cfg.reinit = mode;
    const Rect lane{0, 50, -2, 2, "urban", {}};
    Rig rig(scenario_xml({lane}, {}), cfg);
    rig.step(0, {10, 0});
    EXPECT_FALSE(rig.occluded_at(lane, 0, 25, 0));
    StepResult r = rig.step(1, {0, -5000}, false);
    EXPECT_EQ(rig.occluded_at(lane, 0, 25, 0), mode == "lanelet") << mode;
    EXPECT_EQ(r.occluded_area_all_m2 > 100, mode == "lanelet") << mode;
  }
}

// min_area_m2: after an update, pieces of at most that area are dropped (the
// published code's 1 m2); 0 keeps them. A piece that crosses a join counts
// whole: a 2 x 1 m box over the join of two lanelets (1 m2 on each side),
// about 4.5 m2 after one update's growth (each half alone under 3.5 m2); a
// 2 x 2 m box elsewhere, about 7.5 m2.
TEST(GridReach, MinAreaDropsSmallPiecesWholeAcrossJoins) {
  for (double min_area : {0.0, 3.5, 6.0}) {
    EngineConfig cfg = quiet_config();
    cfg.min_area_m2 = min_area;
    const std::vector<Rect> lanes{{-50, 0, -10, 10, "urban", {1}}, {0, 50, -10, 10, "urban", {}}};
    // Footprints: 2 m2 across the join, 4 m2 (2 x 2) on the second lanelet.
    Rig rig(scenario_xml(lanes, {{0, 9.5, 2, 1}, {20, 9, 2, 2}}), cfg);
    rig.step(0, {0, -9.9});
    EXPECT_TRUE(rig.occluded_at(lanes[0], 0, -0.5, 9.5));
    rig.step(1, {0, -5000}, false);
    const bool small_kept = rig.occluded_at(lanes[0], 0, -0.5, 9.5) && rig.occluded_at(lanes[1], 1, 0.5, 9.5);
    EXPECT_EQ(small_kept, min_area < 6.0) << min_area;
    EXPECT_TRUE(rig.occluded_at(lanes[1], 1, 20, 9)) << min_area;
  }
}

// ---- Containment of an independent continuous oracle ----------------------
//
// The oracle samples every lanelet on a lattice of h = 0.05 m and keeps a
// hidden flag per point. One update: from every hidden point on the hidden
// set's boundary (enough: a segment from an interior point leaves through the
// boundary), every lattice point within R = v * dt straight ahead (x not
// smaller; any direction on sidewalks) inside the lanelet; through a join,
// via sample points of the join opening (the two bounds' common part), with
// what is left of R, into the next lanelets (in topological order, so one
// update crosses any number of them). Map edges (lanelets without
// predecessor) are a source of budget R along their start line. Then points
// in cells the grid saw are removed (the same visible set for both).
struct Oracle {
  const std::vector<Rect>& lanes;
  double h = 0.05;
  struct Lat {
    int nx, ny;
    std::vector<char> hidden;
  };
  std::vector<Lat> lat;
  explicit Oracle(const std::vector<Rect>& l) : lanes(l) {
    for (const Rect& r : lanes) {
      Lat a;
      a.nx = static_cast<int>(std::round((r.x1 - r.x0) / h));
      a.ny = static_cast<int>(std::round((r.y1 - r.y0) / h));
      a.hidden.assign(static_cast<std::size_t>(a.nx) * a.ny, 0);
      lat.push_back(std::move(a));
    }
  }
  double px(std::size_t i, int a) const { return lanes[i].x0 + (a + 0.5) * h; }
  double py(std::size_t i, int b) const { return lanes[i].y0 + (b + 0.5) * h; }
  char& at(std::size_t i, int a, int b) { return lat[i].hidden[static_cast<std::size_t>(a) * lat[i].ny + b]; }
  bool boundary(std::size_t i, int a, int b) {
    const Lat& L = lat[i];
    for (auto [da, db] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
      const int x = a + da, y = b + db;
      if (x < 0 || y < 0 || x >= L.nx || y >= L.ny) return true;  // lanelet edge: may lead on
      if (!at(i, x, y)) return true;
    }
    return false;
  }
  // Marks the points of lanelet i within `budget` of (x, y) (forward only
  // unless walkable) in `out`, and raises the opening budgets of its joins.
  void reach(std::size_t i, double x, double y, double budget, std::vector<std::vector<char>>& out,
             std::vector<std::vector<double>>& open_budget) {
    const Rect& l = lanes[i];
    const bool walk = l.type == "sidewalk";
    const int a0 = std::max(0, static_cast<int>(std::floor((x - budget - l.x0) / h)));
    const int a1 = std::min(lat[i].nx - 1, static_cast<int>(std::ceil((x + budget - l.x0) / h)));
    const int b0 = std::max(0, static_cast<int>(std::floor((y - budget - l.y0) / h)));
    const int b1 = std::min(lat[i].ny - 1, static_cast<int>(std::ceil((y + budget - l.y0) / h)));
    for (int a = a0; a <= a1; ++a) {
      if (!walk && px(i, a) < x) continue;
      for (int b = b0; b <= b1; ++b)
        if (std::hypot(px(i, a) - x, py(i, b) - y) <= budget) out[i][static_cast<std::size_t>(a) * lat[i].ny + b] = 1;
    }
    if (x + budget < l.x1) return;
    for (int s : l.succ) {
      const Rect& n = lanes[static_cast<std::size_t>(s)];
      const double lo = std::max(l.y0, n.y0), hi = std::min(l.y1, n.y1);
      std::vector<double>& ob = open_budget[static_cast<std::size_t>(s)];
      for (std::size_t k = 0; k < ob.size(); ++k) {
        const double oy = n.y0 + (k + 0.5) * h;
        if (oy < lo || oy > hi) continue;
        ob[k] = std::max(ob[k], budget - std::hypot(l.x1 - x, oy - y));
      }
    }
  }
  // One update of R = speed * dt on lanelets given in topological order.
  void update(const std::vector<double>& R, const std::vector<std::size_t>& order) {
    std::vector<std::vector<char>> out;
    std::vector<std::vector<double>> open_budget;
    for (std::size_t i = 0; i < lanes.size(); ++i) {
      out.push_back(lat[i].hidden);
      open_budget.emplace_back(static_cast<std::size_t>(lat[i].ny), -1.0);
      bool has_pred = false;
      for (const Rect& o : lanes)
        for (int s : o.succ) has_pred |= s == static_cast<int>(i);
      if (!has_pred) std::fill(open_budget[i].begin(), open_budget[i].end(), R[i]);  // the map edge
    }
    for (std::size_t i : order) {
      for (int a = 0; a < lat[i].nx; ++a)
        for (int b = 0; b < lat[i].ny; ++b)
          if (at(i, a, b) && boundary(i, a, b)) reach(i, px(i, a), py(i, b), R[i], out, open_budget);
      for (int b = 0; b < lat[i].ny; ++b)
        if (open_budget[i][static_cast<std::size_t>(b)] >= 0)
          reach(i, lanes[i].x0, py(i, b), open_budget[i][static_cast<std::size_t>(b)], out, open_budget);
    }
    for (std::size_t i = 0; i < lanes.size(); ++i) lat[i].hidden = out[i];
  }
};

// A random lane graph: a main chain with short lanelets, a split into two
// side-by-side lanelets of other widths and a merge back, and a sidewalk.
std::vector<Rect> random_graph(std::mt19937& rng) {
  std::uniform_real_distribution<double> U(0, 1);
  std::vector<Rect> l;
  double x = 0;
  auto add = [&](double len, double y0, double y1, std::string type = "urban") {
    l.push_back({x, x + len, y0, y1, type, {}});
    x += len;
    return static_cast<int>(l.size()) - 1;
  };
  int prev = add(12 + 8 * U(rng), -2, 2);
  for (int k = 0; k < 3; ++k) {  // short lanelets of changing width
    const double w = 3 + 3 * U(rng), off = U(rng) - 0.5;
    const int n = add(0.2 + 0.6 * U(rng), off - w / 2, off + w / 2);
    l[static_cast<std::size_t>(prev)].succ.push_back(n);
    prev = n;
  }
  // Split: upper and lower lanelets, then a merge.
  const double xs = x, len = 6 + 6 * U(rng);
  const int up = add(len, 0.5 * U(rng), 3.5 + U(rng));
  x = xs;
  const int dn = add(len, -3.5 - U(rng), -0.5 * U(rng));
  l[static_cast<std::size_t>(prev)].succ = {up, dn};
  const int m = add(10, -2.5, 2.5);
  l[static_cast<std::size_t>(up)].succ.push_back(m);
  l[static_cast<std::size_t>(dn)].succ.push_back(m);
  const double xe = x;
  x = 0;
  add(xe, 6, 8, "sidewalk");
  return l;
}

struct Containment {
  long misses = 0;    // hidden oracle points in cells called empty, beyond one cell of the oracle's edge
  double extra = 0;   // grid area / oracle area - 1, summed over all steps
  std::string first;  // the first miss
};

// Six random lane graphs, 30 steps each with random ego positions and boxes,
// updates every 1, 2 or 3 steps; the same visible cells for both models.
Containment containment(const std::string& model) {
  std::mt19937 rng(20261216);
  std::uniform_real_distribution<double> U(0, 1);
  Containment out;
  double grid_area = 0, oracle_area = 0;
  for (int trial = 0; trial < 6; ++trial) {
    const std::vector<Rect> lanes = random_graph(rng);
    const double xmax = lanes.back().x1;
    std::vector<std::array<double, 4>> boxes;
    for (int b = 0; b < 5; ++b) boxes.push_back({xmax * U(rng), -3 + 6 * U(rng), 1 + 3 * U(rng), 1 + U(rng)});
    EngineConfig cfg;
    cfg.tracking_model = model;
    cfg.sensor_range_m = 15;
    cfg.reinit = "none";
    cfg.update_every = 1 + trial % 3;
    Rig rig(scenario_xml(lanes, boxes), cfg);
    Oracle oracle(lanes);
    std::vector<std::size_t> order(lanes.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;  // built in topological order
    std::vector<double> R;
    for (const Rect& l : lanes)
      R.push_back((l.type == "sidewalk" ? cfg.speed_sidewalk_mps : cfg.speed_urban_mps) * 0.1 * cfg.update_every);
    auto seen = [&](std::size_t i, int a, int b) {
      auto [r, c] = rig.cell(lanes[i], i, oracle.px(i, a), oracle.py(i, b));
      return rig.eng->visible(rig.eng->grids()[i], r, c);
    };
    const int near = static_cast<int>(std::ceil(cfg.resolution_m / oracle.h));
    for (int t = 0; t < 30; ++t) {
      rig.step(t, Vec2(xmax * U(rng), -1.5 + 3 * U(rng)));
      if (t > 0 && t % cfg.update_every == 0) oracle.update(R, order);
      for (std::size_t i = 0; i < lanes.size(); ++i) {
        for (int a = 0; a < oracle.lat[i].nx; ++a)
          for (int b = 0; b < oracle.lat[i].ny; ++b) {
            char& hid = oracle.at(i, a, b);
            hid = t == 0 ? !seen(i, a, b) : hid && !seen(i, a, b);
          }
        for (int a = 0; a < oracle.lat[i].nx; ++a)
          for (int b = 0; b < oracle.lat[i].ny; ++b) {
            if (!oracle.at(i, a, b)) continue;
            oracle_area += oracle.h * oracle.h;
            if (rig.occluded_at(lanes[i], i, oracle.px(i, a), oracle.py(i, b))) continue;
            bool edge = false;  // within one cell of a point the oracle calls empty
            for (int da = -near; da <= near && !edge; ++da)
              for (int db = -near; db <= near && !edge; ++db) {
                const int x = a + da, y = b + db;
                if (x >= 0 && y >= 0 && x < oracle.lat[i].nx && y < oracle.lat[i].ny) edge = !oracle.at(i, x, y);
              }
            if (edge) continue;
            if (out.misses++ == 0)
              out.first = "trial " + std::to_string(trial) + " step " + std::to_string(t) + " lanelet " +
                          std::to_string(i) + " point (" + std::to_string(oracle.px(i, a)) + ", " +
                          std::to_string(oracle.py(i, b)) + ")";
          }
        const LaneGrid& g = rig.eng->grids()[i];
        for (int r = 0; r < g.rows; ++r)
          for (int c = 0; c < g.cols; ++c)
            if (rig.eng->occluded(g, r, c)) grid_area += rig.eng->cell_area()[g.cell0 + r * g.cols + c];
      }
    }
  }
  out.extra = grid_area / oracle_area - 1.0;
  return out;
}

TEST(GridReach, ContainsTheContinuousReachOnRandomLaneGraphs) {
  const Containment c = containment("disc");
  EXPECT_EQ(c.misses, 0) << "first: hidden " << c.first << " in a cell the grid calls empty";
  // The over-approximation, reported: margins at the edges and the chamfer's.
  std::printf("[ GridReach ] disc model: grid area / oracle area over all steps %.4f (%.1f %% extra)\n", 1 + c.extra,
              100 * c.extra);
  EXPECT_GE(c.extra, 0.0);
  EXPECT_LT(c.extra, 0.10);
}

// The same check has teeth: the along-s model (no lateral growth, one hop
// per update) misses reachable space there.
TEST(GridReach, AlongSModelMissesTheContinuousReach) {
  const Containment c = containment("along_s");
  std::printf("[ GridReach ] along_s model: %ld missed points, area %.1f %% off\n", c.misses, 100 * c.extra);
  EXPECT_GT(c.misses, 0);
}

}  // namespace
}  // namespace umbra
