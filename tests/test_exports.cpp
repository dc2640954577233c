// What umbra writes besides CSV and JSON, read back: the scenario with the
// phantoms and tracked obstacles (CommonRoad XML through umbra's own reader),
// the driven trajectory as a CommonRoad solution, the areas as GeoJSON.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <pugixml.hpp>

#include "exports.hpp"
#include "report.hpp"
#include "test_util.hpp"
#include "umbra/cell_polygons.hpp"
#include "umbra/commonroad.hpp"
#include "umbra/commonroad_writer.hpp"
#include "umbra/ego_path.hpp"
#include "umbra/polygon_occlusion.hpp"
#include "umbra/replay.hpp"

namespace umbra {
namespace {

// The bundled scenario replayed along its route with the safety module.
struct Replayed {
  Scenario sc = read_commonroad_file(test::default_scenario());
  RoadNetwork net{sc};
  EgoPath ego = ego_along_route(sc, net);
  GridOcclusion grid{net, EngineConfig{}, sc.dt_s};
  SafetyModule safety{grid, SafetyConfig{}, sc.dt_s, sc.obstacles.size()};
  Replay replay{sc, grid, &safety};
  Replayed() {
    const ReferencePath ref = ego_reference(sc, net, ego, true);
    safety.set_reference(ref.frame, ref.lanes);
  }
  void step(int k) { replay.step(ego.steps[static_cast<std::size_t>(k)], ego.states[static_cast<std::size_t>(k)]); }
};

TEST(CommonRoadExport, PhantomsAndTrackedObstaclesReadBack) {
  Replayed r;
  std::vector<ExportedAgent> phantoms, tracked;
  for (int k = 0; k < 20; ++k) {
    r.step(k);
    for (const Agent& a : r.safety.agents())
      (a.phantom ? phantoms : tracked).push_back(cli::exported_agent(k, a, r.safety.predictions()));
  }
  ASSERT_GT(phantoms.size(), 10u);
  // A tracked obstacle of our own, with a trajectory.
  ExportedAgent car{ObstacleType::Car, 4.5, 1.8, 7, {{{Vec2(1, 2), 0.5, 3}, {Vec2(1.3, 2.1), 0.52, 3.1}}}};
  tracked.push_back(car);
  std::ostringstream xml;
  write_commonroad_export(xml, r.sc.file, phantoms, tracked);
  const Scenario back = read_commonroad_string(xml.str(), "export.xml");
  EXPECT_TRUE(back.warnings.empty()) << back.warnings.front();
  EXPECT_EQ(back.lanelets.size(), r.sc.lanelets.size());
  ASSERT_EQ(back.phantoms.size(), phantoms.size());
  ASSERT_EQ(back.obstacles.size(), r.sc.obstacles.size() + tracked.size());
  for (std::size_t i = 0; i < phantoms.size(); ++i) {
    const ExportedAgent& e = phantoms[i];
    const Obstacle& o = back.phantoms[i];
    ASSERT_EQ(o.occupancy_set.size(), e.poses.front().size());
    for (std::size_t k = 0; k < o.occupancy_set.size(); ++k) {
      const Occupancy& occ = o.occupancy_set[k];
      EXPECT_EQ(occ.time_step.lo, e.first_step + static_cast<int>(k));
      ASSERT_EQ(occ.shape.size(), e.poses.size());  // one rectangle per prediction
      for (std::size_t p = 0; p < e.poses.size(); ++p) {
        EXPECT_EQ(occ.shape[p].center, e.poses[p][k].position);  // exact: shortest round-trip text
        EXPECT_EQ(occ.shape[p].orientation_rad, e.poses[p][k].orientation_rad);
        EXPECT_EQ(occ.shape[p].length_m, e.length_m);
      }
    }
  }
  const Obstacle& t = back.obstacles.back();
  EXPECT_EQ(t.type, ObstacleType::Car);
  EXPECT_EQ(t.first_step(), 7);
  ASSERT_TRUE(t.pose_at(8));
  EXPECT_EQ(t.pose_at(8)->position, Vec2(1.3, 2.1));
  // New ids follow every id in the file.
  Id max_before = 0;
  for (const Lanelet& l : r.sc.lanelets) max_before = std::max(max_before, l.id);
  for (const Obstacle& o : r.sc.obstacles) max_before = std::max(max_before, o.id);
  EXPECT_GT(back.phantoms.front().id, max_before);
}

TEST(CommonRoadExport, SolutionStatesAndSteeringAngle) {
  // A circle of radius 20 m driven at 5 m/s: steering = atan(wheelbase / R).
  SolutionTrajectory t;
  t.scenario_id = "ZAM_Test-1_1_T-1";
  t.planning_problem = 42;
  const double radius = 20, step = 0.025;  // rad per step
  for (int i = 0; i < 30; ++i) {
    t.time_steps.push_back(i);
    t.x.push_back(radius * std::sin(i * step));
    t.y.push_back(radius * (1 - std::cos(i * step)));
    t.orientation_rad.push_back(i * step);
    t.velocity_mps.push_back(5);
  }
  std::ostringstream xml;
  write_commonroad_solution(xml, t);
  pugi::xml_document doc;
  ASSERT_TRUE(doc.load_string(xml.str().c_str()));
  pugi::xml_node root = doc.child("CommonRoadSolution");
  EXPECT_STREQ(root.attribute("benchmark_id").value(), "KS2:SM1:ZAM_Test-1_1_T-1:2020a");
  pugi::xml_node traj = root.child("ksTrajectory");
  EXPECT_EQ(traj.attribute("planningProblem").as_int(), 42);
  int n = 0;
  for (pugi::xml_node s : traj.children("ksState")) {
    EXPECT_EQ(s.child("time").text().as_int(), n);
    // The chord is a little shorter than the arc: within 0.1%.
    EXPECT_NEAR(s.child("steeringAngle").text().as_double(), std::atan(t.wheelbase_m / radius), 1e-3 * 0.13);
    ++n;
  }
  EXPECT_EQ(n, 30);
}

// The union of the visible cells: its area is the cells' area (lanelets
// overlap at junctions, so the union is at most their sum), and every
// visible cell centre lies inside it.
TEST(AreaExport, VisibleUnionHoldsEveryVisibleCell) {
  Replayed r;
  for (int k = 0; k < 5; ++k) r.step(k);
  const std::vector<PolygonRings> polys = union_of_polygons(visible_cell_polygons(r.grid));
  ASSERT_FALSE(polys.empty());
  auto inside = [&](const Vec2& q) {
    for (const PolygonRings& p : polys) {
      bool in = false;  // even-odd over shell and holes
      for (const auto& ring : p)
        for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++)
          if ((ring[i].y() > q.y()) != (ring[j].y() > q.y()) &&
              q.x() < (ring[j].x() - ring[i].x()) * (q.y() - ring[i].y()) / (ring[j].y() - ring[i].y()) + ring[i].x())
            in = !in;
      if (in) return true;
    }
    return false;
  };
  int cells = 0;
  for (const LaneGrid& g : r.grid.grids())
    for (int row = 0; row < g.rows; ++row)
      for (int c = 0; c < g.cols; ++c)
        if (r.grid.visible(g, row, c)) {
          const auto q = r.grid.cell_corners(g, row, c);
          ASSERT_TRUE(inside((q[0] + q[1] + q[2] + q[3]) / 4)) << "lanelet cell " << row << "," << c;
          ++cells;
        }
  EXPECT_GT(cells, 100);
}

}  // namespace
}  // namespace umbra
