// The Lanelet2 reader (engine/io/include/umbra/lanelet2.hpp) and the format
// dispatcher: the two shared maps, a hand-made map with known geometry,
// projections against closed forms, and bad maps.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>

#include <gtest/gtest.h>

#include "test_util.hpp"
#include "umbra/error.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/lanelet2.hpp"
#include "umbra/road_network.hpp"
#include "umbra/route.hpp"
#include "umbra/scenario_file.hpp"

namespace umbra {
namespace {

std::string maps_dir() { return std::string(UMBRA_SHARED_DIR) + "/maps/lanelet2"; }
std::string mapping_example() { return maps_dir() + "/mapping_example.osm"; }
std::string autoware_map() { return maps_dir() + "/autoware_test_map.osm"; }

#define UMBRA_REQUIRE_SHARED_MAPS()                                                               \
  if (std::filesystem::exists(mapping_example())) {                                               \
  } else if (::umbra::test::kSharedRequired)                                                      \
    FAIL() << "shared maps required (UMBRA_REQUIRE_SHARED_DATA) but not found at " << maps_dir(); \
  else GTEST_SKIP() << "shared maps not found at " << maps_dir()

std::map<LaneletType, int> count_types(const Scenario& sc) {
  std::map<LaneletType, int> n;
  for (const Lanelet& l : sc.lanelets)
    for (LaneletType t : l.types) ++n[t];
  return n;
}

// Every successor link joins A's bound ends to B's bound starts.
void expect_successors_coincide(const Scenario& sc, double tol_m) {
  int links = 0;
  for (const Lanelet& a : sc.lanelets)
    for (Id s : a.successors) {
      const Lanelet* b = sc.find_lanelet(s);
      ASSERT_NE(b, nullptr);
      EXPECT_LE((a.left_bound.back() - b->left_bound.front()).norm(), tol_m) << a.id << " -> " << s;
      EXPECT_LE((a.right_bound.back() - b->right_bound.front()).norm(), tol_m) << a.id << " -> " << s;
      ++links;
    }
  EXPECT_GT(links, 0);
}

// Steps a grid engine a few times from the first lanelet's centre.
double visible_area_after_steps(const RoadNetwork& net, const Lanelet2Map& m) {
  EngineConfig cfg;
  cfg.threads = 1;
  GridOcclusion eng(net, cfg, m.scenario.dt_s, m.scenario.file);
  eng.set_static_segments(m.occluder_segments);
  const Lane& first = net.lane(0);
  const Vec2 ego = first.frame.point(0.5 * first.length(), 0.0);
  double visible = 0.0;
  for (int t = 0; t < 3; ++t) visible = eng.step(t, EgoState{ego, 0.0, 5.0}, Outlines{}, Outlines{}).visible_area_m2;
  return visible;
}

// A route from the middle of lane `from` (heading along it) to lane `to`.
Route route_between(const RoadNetwork& net, const Scenario& sc, int from, Id to) {
  PlanningProblem pp;
  pp.id = 1;
  const Lane& a = net.lane(from);
  pp.initial_state.position = a.frame.point(0.5 * a.length());
  const double heading = a.frame.heading(0.5 * a.length());
  pp.initial_state.orientation_rad = Interval{heading, heading};
  State goal;
  goal.position_lanelets = {to};
  pp.goal_states = {goal};
  return plan_route(net, pp, sc.file);
}

TEST(Lanelet2Shared, MappingExampleCountsAndConnectivity) {
  UMBRA_REQUIRE_SHARED_MAPS();
  const Lanelet2Map m = read_lanelet2_file(mapping_example());
  const Scenario& sc = m.scenario;
  EXPECT_EQ(sc.version, "lanelet2");
  EXPECT_EQ(sc.file, mapping_example());
  EXPECT_TRUE(sc.obstacles.empty());
  EXPECT_TRUE(sc.planning_problems.empty());
  // Counted in the raw file with python's xml.etree: relations with
  // type=lanelet by subtype (all location=urban): road 337, crosswalk 8,
  // bicycle_lane 14, highway 8, walkway 2, rail 2 (no umbra type).
  ASSERT_EQ(sc.lanelets.size(), 371u);
  auto n = count_types(sc);
  EXPECT_EQ(n[LaneletType::Urban], 337);
  EXPECT_EQ(n[LaneletType::Crosswalk], 8);
  EXPECT_EQ(n[LaneletType::BicycleLane], 14);
  EXPECT_EQ(n[LaneletType::Highway], 8);
  EXPECT_EQ(n[LaneletType::Sidewalk], 2);
  EXPECT_EQ(n[LaneletType::Unknown], 2);
  // Counted the same way: ways with type wall (36) or fence (11) hold 76
  // segments, the 3 multipolygons with subtype=building 28: 104 in all.
  EXPECT_EQ(m.occluder_segments.size(), 104u);
  expect_successors_coincide(sc, Lanelet2Options{}.coincident_tolerance_m + 1e-9);
  int same_left = 0;
  for (const Lanelet& l : sc.lanelets) same_left += l.adjacent_left && l.adjacent_left->same_direction;
  // 116 lanelets whose left way is another lanelet's right way (python, by
  // way id), each a same-direction neighbour once both bounds run in
  // driving direction.
  EXPECT_EQ(same_left, 116);
}

TEST(Lanelet2Shared, AutowareMapUsesLocalCoordinates) {
  UMBRA_REQUIRE_SHARED_MAPS();
  const Lanelet2Map m = read_lanelet2_file(autoware_map());
  const Scenario& sc = m.scenario;
  // Counted in the raw file: road 40, crosswalk 4, road_shoulder 4.
  ASSERT_EQ(sc.lanelets.size(), 48u);
  auto n = count_types(sc);
  EXPECT_EQ(n[LaneletType::Urban], 40);
  EXPECT_EQ(n[LaneletType::Crosswalk], 4);
  EXPECT_EQ(n[LaneletType::Shoulder], 4);
  EXPECT_TRUE(m.occluder_segments.empty());  // no walls, fences or buildings in the file
  // Node 285 (the file's first) has local_x 3774.4814, local_y 73745.2383;
  // the coordinates are those tags, not a projection of lat/lon.
  bool found = false;
  for (const Lanelet& l : sc.lanelets)
    for (const auto* b : {&l.left_bound, &l.right_bound})
      for (const Vec2& p : *b) found = found || (p - Vec2(3774.4814, 73745.2383)).norm() < 1e-9;
  EXPECT_TRUE(found);
  // speed_limit tags: 38 lanelets "30", 10 lanelets "10" (km/h).
  int v30 = 0, v10 = 0;
  for (const Lanelet& l : sc.lanelets) {
    ASSERT_TRUE(l.speed_limit_mps.has_value()) << l.id;
    v30 += std::abs(*l.speed_limit_mps - 30 / 3.6) < 1e-9;
    v10 += std::abs(*l.speed_limit_mps - 10 / 3.6) < 1e-9;
  }
  EXPECT_EQ(v30, 38);
  EXPECT_EQ(v10, 10);
  expect_successors_coincide(sc, 1e-9);
}

TEST(Lanelet2Shared, NetworksGridsAndRoutes) {
  UMBRA_REQUIRE_SHARED_MAPS();
  for (const std::string& f : {mapping_example(), autoware_map()}) {
    SCOPED_TRACE(f);
    const Lanelet2Map m = read_lanelet2_file(f);
    const RoadNetwork net(m.scenario);
    EXPECT_EQ(net.size(), m.scenario.lanelets.size());
    EXPECT_GT(visible_area_after_steps(net, m), 0.0);
    // The longest successor chain's route: from its first to its last lanelet.
    // The first road lanelet (index order) with a chain of 4 or more.
    std::vector<int> chain;
    for (int i = 0; i < static_cast<int>(net.size()) && chain.size() < 4; ++i)
      if (!net.lane(i).walkable) chain = straightest_chain(net, i, 300.0);
    ASSERT_GE(chain.size(), 4u);
    const Route r = route_between(net, m.scenario, chain.front(), net.lane(chain.back()).id);
    EXPECT_TRUE(r.reaches_goal);
    EXPECT_EQ(r.lanes.back(), chain.back());
  }
}

TEST(Lanelet2Shared, DispatcherTellsFormatsApart) {
  UMBRA_REQUIRE_SHARED_MAPS();
  const ScenarioFile l2 = read_scenario_file(mapping_example());
  EXPECT_EQ(l2.format, ScenarioFormat::Lanelet2);
  EXPECT_EQ(l2.scenario.lanelets.size(), 371u);
  EXPECT_EQ(l2.occluder_segments.size(), 104u);
  const ScenarioFile cr = read_scenario_file(test::default_scenario());
  EXPECT_EQ(cr.format, ScenarioFormat::CommonRoad);
  EXPECT_FALSE(cr.scenario.lanelets.empty());
  EXPECT_TRUE(cr.occluder_segments.empty());
}

// Two 3.5 m x 50 m lanes side by side (right lane 100, left lane 101 in the
// same direction, sharing way 11), lane 102 succeeding 100, a 10 m x 10 m
// building (way 20, closed) and a wall (way 21). Local coordinates only.
std::string small_map(const std::string& extra_tags = "") {
  std::string x = "<?xml version='1.0'?>\n<osm version='0.6'>\n";
  auto node = [&](int id, double lx, double ly) {
    x += "<node id='" + std::to_string(id) + "'><tag k='local_x' v='" + std::to_string(lx) + "'/><tag k='local_y' v='" +
         std::to_string(ly) + "'/></node>\n";
  };
  node(1, 0, 0), node(2, 50, 0), node(3, 0, 3.5), node(4, 50, 3.5), node(5, 0, 7), node(6, 50, 7);
  node(7, 100, 0), node(8, 100, 3.5);
  node(30, 20, 20), node(31, 30, 20), node(32, 30, 30), node(33, 20, 30), node(34, 0, 40), node(35, 10, 40);
  auto way = [&](int id, std::vector<int> nds, const std::string& tags) {
    x += "<way id='" + std::to_string(id) + "'>";
    for (int n : nds) x += "<nd ref='" + std::to_string(n) + "'/>";
    x += tags + "</way>\n";
  };
  way(10, {1, 2}, "<tag k='type' v='curbstone'/>");
  way(11, {3, 4}, "<tag k='type' v='line_thin'/><tag k='subtype' v='dashed'/>");
  way(12, {5, 6}, "<tag k='type' v='road_border'/>");
  way(13, {2, 7}, "<tag k='type' v='curbstone'/>");
  way(14, {4, 8}, "<tag k='type' v='line_thick'/><tag k='subtype' v='solid'/>");
  way(20, {30, 31, 32, 33, 30}, "<tag k='building' v='yes'/>");
  way(21, {34, 35}, "<tag k='type' v='wall'/>");
  auto lanelet = [&](int id, int left, int right, const std::string& tags) {
    x += "<relation id='" + std::to_string(id) + "'><member type='way' role='left' ref='" + std::to_string(left) +
         "'/><member type='way' role='right' ref='" + std::to_string(right) + "'/>" + tags +
         "<tag k='type' v='lanelet'/></relation>\n";
  };
  lanelet(100, 11, 10, "<tag k='subtype' v='road'/><tag k='speed_limit' v='50 km/h'/>" + extra_tags);
  lanelet(101, 12, 11, "<tag k='subtype' v='highway'/><tag k='speed_limit' v='30mph'/>");
  lanelet(102, 14, 13,
          "<member type='relation' role='regulatory_element' ref='200'/><tag k='subtype' v='road'/>"
          "<tag k='location' v='nonurban'/>");
  x += "<relation id='200'><member type='way' role='refers' ref='21'/><tag k='type' v='regulatory_element'/>"
       "<tag k='subtype' v='speed_limit'/><tag k='sign_type' v='de274-60'/></relation>\n";
  return x + "</osm>\n";
}

double shoelace(const std::vector<Vec2>& p) {
  double a = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec2& u = p[i];
    const Vec2& v = p[(i + 1) % p.size()];
    a += u.x() * v.y() - v.x() * u.y();
  }
  return 0.5 * std::abs(a);
}

TEST(Lanelet2Small, GeometryLinksTagsAndOccluders) {
  const Lanelet2Map m = read_lanelet2_string(small_map(), "small.osm");
  const Scenario& sc = m.scenario;
  ASSERT_EQ(sc.lanelets.size(), 3u);
  const RoadNetwork net(sc);
  double area = 0.0;
  for (const Lane& l : net.lanes()) area += shoelace(l.polygon);
  EXPECT_NEAR(area, 3 * 3.5 * 50.0, 1e-6);
  EngineConfig cfg;
  cfg.threads = 1;
  const GridOcclusion eng(net, cfg, sc.dt_s);
  EXPECT_NEAR(eng.road_area_m2(), 3 * 3.5 * 50.0, 0.01 * 525.0);
  const Lanelet& a = *sc.find_lanelet(100);
  const Lanelet& b = *sc.find_lanelet(101);
  const Lanelet& c = *sc.find_lanelet(102);
  EXPECT_EQ(a.successors, std::vector<Id>{102});
  EXPECT_EQ(c.predecessors, std::vector<Id>{100});
  EXPECT_TRUE(b.successors.empty());
  ASSERT_TRUE(a.adjacent_left.has_value());
  EXPECT_EQ(a.adjacent_left->id, 101);
  EXPECT_TRUE(a.adjacent_left->same_direction);
  ASSERT_TRUE(b.adjacent_right.has_value());
  EXPECT_EQ(b.adjacent_right->id, 100);
  EXPECT_TRUE(b.adjacent_right->same_direction);
  EXPECT_FALSE(a.adjacent_right.has_value());
  EXPECT_EQ(a.types, std::vector<LaneletType>{LaneletType::Urban});
  EXPECT_EQ(b.types, std::vector<LaneletType>{LaneletType::Highway});
  EXPECT_EQ(c.types, std::vector<LaneletType>{LaneletType::Country});
  EXPECT_EQ(a.left_marking, LineMarking::Dashed);
  EXPECT_EQ(a.right_marking, LineMarking::NoMarking);
  EXPECT_EQ(c.left_marking, LineMarking::BroadSolid);
  EXPECT_NEAR(*a.speed_limit_mps, 50 / 3.6, 1e-12);
  EXPECT_NEAR(*b.speed_limit_mps, 30 * 0.44704, 1e-12);
  EXPECT_NEAR(*c.speed_limit_mps, 60 / 3.6, 1e-12);  // regulatory element, sign de274-60
  EXPECT_EQ(a.users_one_way, std::vector<std::string>{"vehicle"});
  // The building's 4 sides and the wall.
  ASSERT_EQ(m.occluder_segments.size(), 5u);
  EXPECT_EQ(m.occluder_segments[0][0], Vec2(20, 20));
  EXPECT_EQ(m.occluder_segments[3][1], Vec2(20, 20));
  EXPECT_EQ(m.occluder_segments[4][1], Vec2(10, 40));
  EXPECT_TRUE(sc.warnings.empty()) << sc.warnings.front();
}

TEST(Lanelet2Small, BidirectionalWalkwayAndWaysDrawnBackwards) {
  std::string x = small_map("<tag k='one_way' v='no'/>");
  // Lane 103: a walkway over lane 101's area whose right way (15, a copy of
  // 11) is drawn from x = 50 to 0, against its left way. Lane 104: the same
  // area with both ways drawn backwards (16 runs like 12 reversed): the
  // roles say which bound is left, so it is read as driving towards +x.
  x.insert(x.find("<relation id='100'"),
           "<way id='15'><nd ref='4'/><nd ref='3'/><tag k='type' v='virtual'/></way>\n"
           "<way id='16'><nd ref='6'/><nd ref='5'/><tag k='type' v='virtual'/></way>\n"
           "<relation id='103'><member type='way' role='left' ref='12'/><member type='way' role='right' ref='15'/>"
           "<tag k='type' v='lanelet'/><tag k='subtype' v='walkway'/><tag k='one_way' v='yes'/></relation>\n"
           "<relation id='104'><member type='way' role='left' ref='16'/><member type='way' role='right' ref='15'/>"
           "<tag k='type' v='lanelet'/><tag k='subtype' v='road'/></relation>\n");
  const Lanelet2Map m = read_lanelet2_string(x, "walk.osm");
  const Lanelet& a = *m.scenario.find_lanelet(100);
  EXPECT_TRUE(a.users_one_way.empty());
  EXPECT_EQ(a.users_bidirectional, std::vector<std::string>{"vehicle"});
  const Lanelet& w = *m.scenario.find_lanelet(103);
  EXPECT_EQ(w.types, std::vector<LaneletType>{LaneletType::Sidewalk});
  EXPECT_TRUE(w.walkable());
  EXPECT_EQ(w.users_bidirectional, std::vector<std::string>{"pedestrian"});
  // The right bound is read reversed, from (0, 3.5) to (50, 3.5).
  EXPECT_EQ(w.left_bound.front(), Vec2(0, 7));
  EXPECT_EQ(w.right_bound.front(), Vec2(0, 3.5));
  EXPECT_EQ(w.right_bound.back(), Vec2(50, 3.5));
  // Its right bound is 100's left bound: a same-direction right neighbour.
  ASSERT_TRUE(w.adjacent_right.has_value());
  EXPECT_EQ(w.adjacent_right->id, 100);
  EXPECT_TRUE(w.adjacent_right->same_direction);
  const Lanelet& r = *m.scenario.find_lanelet(104);
  EXPECT_EQ(r.left_bound.front(), Vec2(0, 7));
  EXPECT_EQ(r.left_bound.back(), Vec2(50, 7));
  EXPECT_EQ(r.right_bound.front(), Vec2(0, 3.5));
}

TEST(Lanelet2Small, UnknownSubtypeAndBadSpeedWarn) {
  std::string x = small_map();
  x.replace(x.find("v='highway'"), 11, "v='hovercraft'");
  x.replace(x.find("v='50 km/h'"), 11, "v='fast'");
  const Lanelet2Map m = read_lanelet2_string(x, "warn.osm");
  EXPECT_EQ(m.scenario.find_lanelet(101)->types, std::vector<LaneletType>{LaneletType::Unknown});
  EXPECT_FALSE(m.scenario.find_lanelet(100)->speed_limit_mps.has_value());
  ASSERT_EQ(m.scenario.warnings.size(), 2u);
  EXPECT_NE(m.scenario.warnings[0].find("warn.osm:"), std::string::npos);
}

// Meridian arc length on WGS84 from the equator to latitude phi (the series
// of Snyder, "Map Projections: A Working Manual", eq. 3-21; sub-millimetre).
double meridian_arc_m(double phi_deg) {
  const double a = 6378137.0, f = 1 / 298.257223563, e2 = f * (2 - f), e4 = e2 * e2, e6 = e4 * e2;
  const double p = phi_deg * std::numbers::pi / 180.0;
  return a * ((1 - e2 / 4 - 3 * e4 / 64 - 5 * e6 / 256) * p -
              (3 * e2 / 8 + 3 * e4 / 32 + 45 * e6 / 1024) * std::sin(2 * p) +
              (15 * e4 / 256 + 45 * e6 / 1024) * std::sin(4 * p) - (35 * e6 / 3072) * std::sin(6 * p));
}

// Lanelet 1 with nodes at the given (lat, lon); node 1 is the first node.
std::string latlon_map(const std::vector<std::pair<double, double>>& ll) {
  std::string x = "<osm>\n";
  char buf[160];
  for (std::size_t i = 0; i < ll.size(); ++i) {
    std::snprintf(buf, sizeof buf, "<node id='%zu' lat='%.9f' lon='%.9f'/>\n", i + 1, ll[i].first, ll[i].second);
    x += buf;
  }
  return x +
         "<way id='10'><nd ref='1'/><nd ref='2'/></way><way id='11'><nd ref='3'/><nd ref='4'/></way>\n"
         "<relation id='1'><member type='way' role='left' ref='10'/><member type='way' role='right' ref='11'/>"
         "<tag k='type' v='lanelet'/><tag k='subtype' v='road'/></relation>\n</osm>\n";
}

TEST(Lanelet2Projection, LocalTransverseMercator) {
  // Left bound: the origin node and 0.001° north; right bound 0.0001° east.
  const std::string x = latlon_map({{49.0, 8.4}, {49.001, 8.4}, {49.0, 8.4001}, {49.001, 8.4001}});
  const Lanelet2Map m = read_lanelet2_string(x, "tm.osm");
  const Lanelet& l = m.scenario.lanelets.at(0);
  EXPECT_NEAR(l.left_bound[0].norm(), 0.0, 1e-9);
  // On the central meridian with scale 1, northing is the meridian arc.
  EXPECT_NEAR(l.left_bound[1].x(), 0.0, 1e-9);
  EXPECT_NEAR(l.left_bound[1].y(), meridian_arc_m(49.001) - meridian_arc_m(49.0), 1e-3);
  EXPECT_NEAR(l.left_bound[1].y(), 111.2, 0.1);
  EXPECT_GT(l.right_bound[0].x(), 7.0);  // 0.0001° of longitude at 49°N: about 7.3 m east
  EXPECT_LT(l.right_bound[0].x(), 7.5);
  // A given origin moves (0, 0) there.
  Lanelet2Options opt;
  opt.origin_latlon_deg = std::pair{49.001, 8.4};
  const Lanelet2Map mo = read_lanelet2_string(x, "tm.osm", opt);
  const Lanelet& o = mo.scenario.lanelets.at(0);
  EXPECT_NEAR(o.left_bound[1].norm(), 0.0, 1e-9);
}

TEST(Lanelet2Projection, PartlyLocalMapsAreProjected) {
  // Node 2 alone has local_x/local_y: lat/lon for all, with a warning.
  std::string x = latlon_map({{49.0, 8.4}, {49.001, 8.4}, {49.0, 8.4001}, {49.001, 8.4001}});
  x.replace(x.find("lon='8.400000000'/>\n<node id='3'"), 19,
            "lon='8.400000000'><tag k='local_x' v='5'/><tag k='local_y' v='5'/></node>");
  const Lanelet2Map m = read_lanelet2_string(x, "part.osm");
  EXPECT_NEAR(m.scenario.lanelets.at(0).left_bound[1].y(), meridian_arc_m(49.001) - meridian_arc_m(49.0), 1e-3);
  // The other two: the untyped bound ways' markings.
  ASSERT_EQ(m.scenario.warnings.size(), 3u);
  int partly = 0;
  for (const std::string& w : m.scenario.warnings)
    partly += w.find("3 of 4 lanelet node(s) have no local_x/local_y") != std::string::npos;
  EXPECT_EQ(partly, 1);
}

TEST(Lanelet2Projection, Utm) {
  // Zone 32's central meridian is 9°E: easting 500,000 m, northing 0.9996
  // times the meridian arc.
  const std::string x = latlon_map({{0.0, 9.0}, {49.0, 9.0}, {0.0, 9.001}, {49.0, 9.001}});
  Lanelet2Options opt;
  opt.projection = Lanelet2Options::Projection::Utm;
  const Lanelet2Map m = read_lanelet2_string(x, "utm.osm", opt);
  const Lanelet& l = m.scenario.lanelets.at(0);
  EXPECT_NEAR(l.left_bound[0].x(), 500000.0, 1e-6);
  EXPECT_NEAR(l.left_bound[0].y(), 0.0, 1e-6);
  EXPECT_NEAR(l.left_bound[1].x(), 500000.0, 1e-6);
  EXPECT_NEAR(l.left_bound[1].y(), 0.9996 * meridian_arc_m(49.0), 1e-3);
  opt.utm_zone = 31;  // forced zone: 9°E is 6° east of zone 31's meridian
  EXPECT_GT(read_lanelet2_string(x, "utm.osm", opt).scenario.lanelets.at(0).left_bound[0].x(), 1.1e6);
}

void expect_input_error(const std::string& xml, const std::string& where, const std::string& what) {
  try {
    read_lanelet2_string(xml, "bad.osm");
    ADD_FAILURE() << "no InputError, expected " << where << " " << what;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(where), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

TEST(Lanelet2Bad, MapsThatCannotBeRead) {
  const std::string good = small_map();
  // Way 10 names node 99, which does not exist (way 10 is on line 17).
  std::string missing = good;
  missing.replace(missing.find("<nd ref='1'/>"), 13, "<nd ref='99'/>");
  expect_input_error(missing, "bad.osm:17:", "missing node 99");
  // Truncated in the middle of way 12 (line 19).
  expect_input_error(good.substr(0, good.find("<way id='12'>") + 20), "bad.osm:19:", "malformed XML");
  // A bound with one point: way 13 (line 20) holds only node 2.
  std::string one = good;
  one.replace(one.find("<nd ref='2'/><nd ref='7'/>"), 26, "<nd ref='2'/>");
  expect_input_error(one, "bad.osm:20:", "fewer than 2 points");
  // A non-numeric coordinate on node 3 (line 5).
  std::string nan = good;
  nan.replace(nan.find("v='3.500000'"), 12, "v='north'");
  expect_input_error(nan, "bad.osm:5:", "not a finite number");
  // A lanelet without its right way; a reference to a missing way.
  std::string noright = good;
  noright.replace(noright.find("role='right' ref='10'"), 21, "role='middle' ref='10'");
  expect_input_error(noright, "bad.osm:", "no right way");
  std::string noway = good;
  noway.replace(noway.find("role='right' ref='10'"), 21, "role='right' ref='77'");
  expect_input_error(noway, "bad.osm:", "missing way 77");
  expect_input_error("<commonRoad/>", "bad.osm:1:", "expected <osm>");
  expect_input_error("<osm><node id='1' lat='91' lon='0'/></osm>", "bad.osm:1:", "beyond");
}

TEST(Lanelet2Bad, FileBeyondTheLimit) {
  ReaderLimits lim;
  lim.max_file_bytes = 100;
  EXPECT_THROW(read_lanelet2_string(small_map(), "big.osm", {}, lim), InputError);
  const auto dir = std::filesystem::temp_directory_path() / "umbra_lanelet2_test";
  std::filesystem::create_directories(dir);
  const std::string f = (dir / "big.osm").string();
  std::ofstream(f) << small_map();
  EXPECT_THROW(read_lanelet2_file(f, {}, lim), InputError);
  EXPECT_EQ(read_lanelet2_file(f).scenario.lanelets.size(), 3u);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace umbra
