// CommonRoad XML reader. Lenient where real files break the schema but the
// meaning is clear (element order, 2018b/2020a mixes, unknown enum values:
// warn), strict where it is not (numbers, geometry, references: throw).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <unordered_map>
#include <unordered_set>

#include <pugixml.hpp>

#include "umbra/commonroad.hpp"
#include "umbra/error.hpp"
#include "xml_input.hpp"

namespace umbra {
namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

using io_detail::LineIndex;

// Skipped time steps across which an obstacle would have to move faster than
// its kind can (docs/design.md, "Skipped time steps"): the shared
// pedestrian-crowd files place pedestrians at steps 0 and 1 some 100 m from
// where they walk from step 20 on, which interpolation turns into 50-160 m/s
// pedestrians sweeping the road. Above these speeds the obstacle is absent
// inside the gap. A fast runner, a racing cyclist, a vehicle at 250 km/h.
constexpr double kPlausiblePedestrianMps = 7.0;
constexpr double kPlausibleBicycleMps = 20.0;
constexpr double kPlausibleVehicleMps = 70.0;

double plausible_speed_mps(ObstacleType t) {
  if (t == ObstacleType::Pedestrian) return kPlausiblePedestrianMps;
  if (t == ObstacleType::Bicycle) return kPlausibleBicycleMps;
  return kPlausibleVehicleMps;
}

class Reader {
 public:
  Reader(std::string name, const ReaderLimits& limits, const LineIndex& lines)
      : name_(std::move(name)), limits_(limits), lines_(lines) {}

  Scenario read(const pugi::xml_document& doc) {
    pugi::xml_node root = doc.child("commonRoad");
    if (!root) {
      pugi::xml_node first = doc.first_child();
      while (first && first.type() != pugi::node_element) first = first.next_sibling();
      fail(first, first ? "root element is <" + std::string(first.name()) + ">, expected <commonRoad>"
                        : "no <commonRoad> root element");
    }
    Scenario sc;
    sc.file = name_;
    sc.version = root.attribute("commonRoadVersion").as_string();
    sc.benchmark_id = root.attribute("benchmarkID").as_string();
    if (sc.version.empty()) warn(root, "no commonRoadVersion attribute; reading as 2020a");
    {
      pugi::xml_attribute a = root.attribute("timeStepSize");
      if (!a) fail(root, "missing timeStepSize attribute (the time step)");
      double dt = 0.0;
      if (!parse_double(a.value(), dt) || !std::isfinite(dt) || dt <= 0.0 || dt > 3600.0)
        fail(root, "timeStepSize \"" + std::string(a.value()) + "\" is not a positive time step in seconds");
      sc.dt_s = dt;
      dt_s_ = dt;
    }
    for (pugi::xml_node n : root.children()) {
      if (n.type() != pugi::node_element) continue;
      std::string tag = n.name();
      if (tag == "lanelet") sc.lanelets.push_back(lanelet(n));
      else if (tag == "trafficSign") sc.traffic_signs.push_back(traffic_sign(n));
      else if (tag == "trafficLight") sc.traffic_lights.push_back(traffic_light(n));
      else if (tag == "intersection") sc.intersections.push_back(intersection(n));
      else if (tag == "staticObstacle") sc.obstacles.push_back(obstacle(n, ObstacleRole::Static));
      else if (tag == "dynamicObstacle") sc.obstacles.push_back(obstacle(n, ObstacleRole::Dynamic));
      else if (tag == "environmentObstacle") sc.obstacles.push_back(obstacle(n, ObstacleRole::Environment));
      else if (tag == "obstacle") sc.obstacles.push_back(obstacle(n, std::nullopt));
      else if (tag == "planningProblem") sc.planning_problems.push_back(planning_problem(n));
      else if (tag == "phantomObstacle") sc.phantoms.push_back(phantom(n));
      else if (tag == "location" || tag == "scenarioTags") continue;
      else warn(n, "unknown element <" + tag + "> ignored");
    }
    check_references(sc);
    apply_speed_limits(sc);
    sc.warnings = std::move(warnings_);
    return sc;
  }

 private:
  [[noreturn]] void fail(pugi::xml_node n, const std::string& what) const {
    throw InputError(name_, n ? lines_.line_of(n.offset_debug()) : 0, what);
  }
  void warn(pugi::xml_node n, const std::string& what) {
    warnings_.push_back(InputError::format(name_, n ? lines_.line_of(n.offset_debug()) : 0, what));
  }
  int line(pugi::xml_node n) const { return lines_.line_of(n.offset_debug()); }

  static bool parse_double(std::string_view s, double& out) {
    s = trim(s);
    if (!s.empty() && s.front() == '+') s.remove_prefix(1);
    if (s.empty()) return false;
    auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
    if (ec == std::errc::result_out_of_range) {
      out = std::numeric_limits<double>::infinity();
      return p == s.data() + s.size();
    }
    return ec == std::errc() && p == s.data() + s.size();
  }

  pugi::xml_node need(pugi::xml_node parent, const char* child) const {
    pugi::xml_node c = parent.child(child);
    if (!c) fail(parent, "<" + std::string(parent.name()) + "> has no <" + child + "> (" + lower(child) + " missing)");
    return c;
  }

  double number(pugi::xml_node n, const char* what) const {
    double v = 0.0;
    std::string_view text = n.text().get();
    if (!parse_double(text, v)) fail(n, std::string(what) + " \"" + std::string(trim(text)) + "\" is not a number");
    if (!std::isfinite(v)) fail(n, std::string(what) + " \"" + std::string(trim(text)) + "\" is not a finite number");
    return v;
  }
  double coordinate(pugi::xml_node n, const char* what) const {
    double v = number(n, what);
    if (std::abs(v) > limits_.max_abs_coordinate_m)
      fail(n, std::string(what) + " " + std::string(trim(n.text().get())) + " is absurd (beyond " +
                  std::to_string(limits_.max_abs_coordinate_m) + " m)");
    return v;
  }
  Vec2 point(pugi::xml_node n) const {
    return {coordinate(need(n, "x"), "x coordinate"), coordinate(need(n, "y"), "y coordinate")};
  }
  Id id_attr(pugi::xml_node n, const char* attr = "id") const {
    pugi::xml_attribute a = n.attribute(attr);
    if (!a) fail(n, "<" + std::string(n.name()) + "> has no " + attr + " attribute");
    std::string_view s = trim(a.value());
    Id v = 0;
    auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc() || p != s.data() + s.size() || s.empty())
      fail(n, std::string(attr) + " \"" + std::string(s) + "\" is not an integer id");
    return v;
  }

  // <exact> or <intervalStart>/<intervalEnd>; a bare number is accepted too.
  Interval interval(pugi::xml_node n, const char* what) const {
    if (pugi::xml_node e = n.child("exact")) {
      double v = number(e, what);
      return {v, v};
    }
    pugi::xml_node s = n.child("intervalStart"), e = n.child("intervalEnd");
    if (s && e) {
      Interval iv{number(s, what), number(e, what)};
      if (iv.lo > iv.hi) fail(n, std::string(what) + " interval starts after it ends");
      return iv;
    }
    if (s || e) fail(n, std::string(what) + " interval needs both intervalStart and intervalEnd");
    if (!trim(n.text().get()).empty()) {
      double v = number(n, what);
      return {v, v};
    }
    fail(n, std::string(what) + " has neither <exact> nor an interval");
  }
  Interval time_interval(pugi::xml_node n) const {
    Interval t = interval(n, "time");
    if (t.lo < 0 || t.hi > limits_.max_time_step)
      fail(n, "time step " + std::to_string(t.lo) + " is negative or beyond the limit of " +
                  std::to_string(limits_.max_time_step));
    if (t.lo != std::floor(t.lo) || t.hi != std::floor(t.hi))
      fail(n, "time \"" + std::string(trim(n.text().get())) + "\" is not a whole time step");
    return t;
  }

  std::vector<Vec2> bound(pugi::xml_node b, LineMarking& marking) {
    std::vector<Vec2> pts;
    for (pugi::xml_node p : b.children("point")) pts.push_back(point(p));
    if (pts.size() < 2)
      fail(b, "<" + std::string(b.name()) + "> has " + std::to_string(pts.size()) + " point(s), fewer than 2 points");
    if (pugi::xml_node m = b.child("lineMarking")) marking = line_marking(m);
    return pts;
  }

  LineMarking line_marking(pugi::xml_node m) {
    static const std::map<std::string, LineMarking> k = {{"dashed", LineMarking::Dashed},
                                                         {"solid", LineMarking::Solid},
                                                         {"broad_dashed", LineMarking::BroadDashed},
                                                         {"broad_solid", LineMarking::BroadSolid},
                                                         {"no_marking", LineMarking::NoMarking},
                                                         {"unknown", LineMarking::Unknown}};
    std::string v = lower(std::string(trim(m.text().get())));
    auto it = k.find(v);
    if (it != k.end()) return it->second;
    warn(m, "unknown lineMarking \"" + v + "\" read as unknown marking");
    return LineMarking::Unknown;
  }

  LaneletType lanelet_type(pugi::xml_node t) {
    static const std::map<std::string, LaneletType> k = {{"urban", LaneletType::Urban},
                                                         {"country", LaneletType::Country},
                                                         {"highway", LaneletType::Highway},
                                                         {"interstate", LaneletType::Interstate},
                                                         {"intersection", LaneletType::Intersection},
                                                         {"sidewalk", LaneletType::Sidewalk},
                                                         {"crosswalk", LaneletType::Crosswalk},
                                                         {"buslane", LaneletType::BusLane},
                                                         {"bicyclelane", LaneletType::BicycleLane},
                                                         {"driveway", LaneletType::DriveWay},
                                                         {"maincarriageway", LaneletType::MainCarriageWay},
                                                         {"accessramp", LaneletType::AccessRamp},
                                                         {"exitramp", LaneletType::ExitRamp},
                                                         {"shoulder", LaneletType::Shoulder},
                                                         {"busstop", LaneletType::BusStop},
                                                         {"unknown", LaneletType::Unknown}};
    std::string v = lower(std::string(trim(t.text().get())));
    auto it = k.find(v);
    if (it != k.end()) return it->second;
    warn(t, "unknown laneletType \"" + v + "\" read as unknown");
    return LaneletType::Unknown;
  }

  Lanelet lanelet(pugi::xml_node n) {
    Lanelet l;
    l.id = id_attr(n);
    l.line = line(n);
    l.left_bound = bound(need(n, "leftBound"), l.left_marking);
    l.right_bound = bound(need(n, "rightBound"), l.right_marking);
    for (pugi::xml_node c : n.children()) {
      std::string tag = c.name();
      const std::string who = "lanelet " + std::to_string(l.id) + " " + tag;
      if (tag == "predecessor") l.predecessors.push_back(lanelet_ref(c, who));
      else if (tag == "successor") l.successors.push_back(lanelet_ref(c, who));
      else if (tag == "adjacentLeft" || tag == "adjacentRight") {
        LaneletRef r{lanelet_ref(c, who), true};
        std::string dir = lower(c.attribute("drivingDir").as_string("same"));
        if (dir == "opposite") r.same_direction = false;
        else if (dir != "same") warn(c, "unknown drivingDir \"" + dir + "\" read as same");
        (tag == "adjacentLeft" ? l.adjacent_left : l.adjacent_right) = r;
      } else if (tag == "laneletType") l.types.push_back(lanelet_type(c));
      else if (tag == "userOneWay") l.users_one_way.push_back(lower(c.text().get()));
      else if (tag == "userBidirectional") l.users_bidirectional.push_back(lower(c.text().get()));
      else if (tag == "trafficSignRef") l.traffic_signs.push_back(id_attr(c, "ref"));
      else if (tag == "trafficLightRef") l.traffic_lights.push_back(id_attr(c, "ref"));
      else if (tag == "stopLine") {
        if (pugi::xml_node r = c.child("trafficSignRef")) l.stop_line_sign = id_attr(r, "ref");
      } else if (tag == "speedLimit") {
        double v = number(c, "speedLimit");
        if (v <= 0) fail(c, "speedLimit " + std::to_string(v) + " is not positive");
        l.speed_limit_mps = v;
      }
    }
    return l;
  }

  TrafficSign traffic_sign(pugi::xml_node n) {
    TrafficSign s;
    s.id = id_attr(n);
    s.line = line(n);
    for (pugi::xml_node e : n.children("trafficSignElement")) {
      TrafficSignElement el;
      el.sign_id = std::string(trim(need(e, "trafficSignID").text().get()));
      for (pugi::xml_node a : e.children("additionalValue")) el.additional_values.emplace_back(trim(a.text().get()));
      s.elements.push_back(std::move(el));
    }
    if (pugi::xml_node p = n.child("position")) {
      if (pugi::xml_node pt = p.child("point")) s.position = point(pt);
    }
    if (pugi::xml_node v = n.child("virtual")) s.is_virtual = lower(std::string(trim(v.text().get()))) == "true";
    return s;
  }

  TrafficLight traffic_light(pugi::xml_node n) {
    TrafficLight t;
    t.id = id_attr(n);
    t.line = line(n);
    if (pugi::xml_node p = n.child("position")) {
      if (pugi::xml_node pt = p.child("point")) t.position = point(pt);
    }
    t.direction = std::string(trim(n.child("direction").text().get()));
    if (pugi::xml_node a = n.child("active")) t.active = lower(a.text().get()) != "false";
    return t;
  }

  // A reference to a lanelet, checked once every lanelet is read.
  Id lanelet_ref(pugi::xml_node n, const std::string& who) {
    Id r = id_attr(n, "ref");
    pending_refs_.push_back({r, line(n), who});
    return r;
  }
  std::vector<Id> refs(pugi::xml_node parent, const char* tag, const std::string& who) {
    std::vector<Id> out;
    for (pugi::xml_node c : parent.children(tag)) out.push_back(lanelet_ref(c, who));
    return out;
  }

  Intersection intersection(pugi::xml_node n) {
    Intersection x;
    x.id = id_attr(n);
    x.line = line(n);
    for (pugi::xml_node in : n.children("incoming")) {
      IntersectionIncoming inc;
      inc.id = id_attr(in);
      const std::string who = "intersection " + std::to_string(x.id);
      inc.incoming_lanelets = refs(in, "incomingLanelet", who);
      inc.successors_right = refs(in, "successorsRight", who);
      inc.successors_straight = refs(in, "successorsStraight", who);
      inc.successors_left = refs(in, "successorsLeft", who);
      if (pugi::xml_node l = in.child("isLeftOf")) inc.is_left_of = id_attr(l, "ref");
      x.incomings.push_back(std::move(inc));
    }
    for (pugi::xml_node c : n.children("crossing")) {
      auto r = refs(c, "crossingLanelet", "intersection " + std::to_string(x.id) + " crossing");
      x.crossings.insert(x.crossings.end(), r.begin(), r.end());
    }
    return x;
  }

  ShapePrimitive primitive(pugi::xml_node p) const {
    ShapePrimitive s;
    std::string tag = p.name();
    if (tag == "rectangle") {
      s.kind = ShapePrimitive::Kind::Rectangle;
      s.length_m = number(need(p, "length"), "rectangle length");
      s.width_m = number(need(p, "width"), "rectangle width");
      if (s.length_m <= 0 || s.length_m > 1e4)
        fail(p, "rectangle length " + std::to_string(s.length_m) + " must be in (0, 10000] m");
      if (s.width_m <= 0 || s.width_m > 1e4)
        fail(p, "rectangle width " + std::to_string(s.width_m) + " must be in (0, 10000] m");
      if (pugi::xml_node o = p.child("orientation")) s.orientation_rad = number(o, "orientation");
      if (pugi::xml_node c = p.child("center")) s.center = point(c);
    } else if (tag == "circle") {
      s.kind = ShapePrimitive::Kind::Circle;
      s.radius_m = number(need(p, "radius"), "circle radius");
      if (s.radius_m <= 0 || s.radius_m > 1e4)
        fail(p, "circle radius " + std::to_string(s.radius_m) + " must be in (0, 10000] m");
      if (pugi::xml_node c = p.child("center")) s.center = point(c);
    } else {  // polygon
      s.kind = ShapePrimitive::Kind::Polygon;
      for (pugi::xml_node pt : p.children("point")) s.points.push_back(point(pt));
      if (s.points.size() > 1 && s.points.front() == s.points.back()) s.points.pop_back();
      if (s.points.size() < 3) fail(p, "polygon has " + std::to_string(s.points.size()) + " distinct points, needs 3");
    }
    return s;
  }
  Shape shape(pugi::xml_node n, bool required) const {
    Shape out;
    for (pugi::xml_node c : n.children()) {
      std::string tag = c.name();
      if (tag == "rectangle" || tag == "circle" || tag == "polygon") out.push_back(primitive(c));
      else if (tag == "shapeGroup") {
        Shape g = shape(c, true);
        out.insert(out.end(), g.begin(), g.end());
      }
    }
    if (required && out.empty()) fail(n, "<" + std::string(n.name()) + "> holds no shape");
    return out;
  }

  State state(pugi::xml_node n, bool goal) {
    State s;
    s.line = line(n);
    for (pugi::xml_node c : n.children()) {
      std::string tag = c.name();
      if (tag == "time") s.time_step = time_interval(c);
      else if (tag == "position") {
        if (pugi::xml_node pt = c.child("point")) s.position = point(pt);
        s.position_shapes = shape(c, false);
        for (pugi::xml_node l : c.children("lanelet")) s.position_lanelets.push_back(lanelet_ref(l, "goal position"));
        if (!s.position && !s.position_shapes.empty() && !goal) {
          // Uncertain obstacle position given as a region: use its centre.
          const ShapePrimitive& p = s.position_shapes.front();
          if (p.kind == ShapePrimitive::Kind::Polygon) {
            Vec2 m = Vec2::Zero();
            for (const Vec2& q : p.points) m += q;
            s.position = m / static_cast<double>(p.points.size());
          } else {
            s.position = p.center;
          }
          warn(c, "position given as a region; using its centre");
        }
        if (!s.position && s.position_shapes.empty() && s.position_lanelets.empty())
          fail(c, "<position> holds no point, shape or lanelet reference");
      } else if (tag == "orientation") s.orientation_rad = interval(c, "orientation");
      else if (tag == "velocity") s.velocity_mps = interval(c, "velocity");
      else if (tag == "acceleration") s.acceleration_mps2 = interval(c, "acceleration");
      else if (tag == "yawRate") s.yaw_rate_radps = interval(c, "yawRate");
      else if (tag == "slipAngle") s.slip_angle_rad = interval(c, "slipAngle");
    }
    if (!goal) {
      if (!s.time_step) fail(n, "<" + std::string(n.name()) + "> has no <time>");
      if (!s.position) fail(n, "<" + std::string(n.name()) + "> has no <position>");
    }
    return s;
  }

  ObstacleType obstacle_type(pugi::xml_node t) {
    std::string v = lower(std::string(trim(t.text().get())));
    if (const std::optional<ObstacleType> type = obstacle_type_from_string(v)) return *type;
    warn(t, "unknown obstacle type \"" + v + "\" read as unknown");
    return ObstacleType::Unknown;
  }

  // obstacle(), a dynamic obstacle's <trajectory>: states strictly after the
  // initial one; a repeated time step keeps its first state, a step back in
  // time is an error, skipped steps are interpolated (warned once), unless
  // crossing them would take more than the obstacle's plausible speed: then
  // it is absent inside them (warned once).
  void read_trajectory(pugi::xml_node n, Obstacle& o) {
    double last = o.initial_state.time_step->lo;
    bool repeated_warned = false;
    Gaps gaps;
    if (pugi::xml_node tr = n.child("trajectory")) {
      for (pugi::xml_node st : tr.children("state")) {
        State s = state(st, false);
        if (s.time_step->lo < last)
          fail(st, "trajectory time step " + std::to_string(static_cast<long long>(s.time_step->lo)) +
                       " goes back in time (after " + std::to_string(static_cast<long long>(last)) + ")");
        if (s.time_step->lo == last) {
          // Real files repeat a time step (often the initial one): keep the
          // first state for that time, as its successor in time is unknown.
          if (!repeated_warned)
            warn(st, "obstacle " + std::to_string(o.id) + " repeats time step " +
                         std::to_string(static_cast<long long>(last)) + "; later states for it ignored");
          repeated_warned = true;
          continue;
        }
        if (s.time_step->lo > last + 1)
          note_gap(st, o.trajectory.empty() ? o.initial_state : o.trajectory.back(), s, o, gaps);
        last = s.time_step->lo;
        o.trajectory.push_back(std::move(s));
      }
    }
    warn_gaps(o, gaps);
  }

  // The skipped steps of one obstacle, for its two warnings.
  struct Gaps {
    pugi::xml_node first, first_absent;
    long long from = 0, to = 0, missing = 0, absent_from = 0, absent_to = 0, absent = 0;
    double absent_speed_mps = 0;
  };

  // A gap between states a and b (b at node st): counted, and judged by the
  // speed crossing it would take.
  void note_gap(pugi::xml_node st, const State& a, const State& b, Obstacle& o, Gaps& g) {
    const auto ta = static_cast<long long>(a.time_step->lo), tb = static_cast<long long>(b.time_step->lo);
    if (!g.first) g = Gaps{st, {}, ta + 1, tb - 1, 0, 0, 0, 0, 0};
    g.missing += tb - ta - 1;
    if (!a.position || !b.position) return;
    const double speed = (*b.position - *a.position).norm() / (static_cast<double>(tb - ta) * dt_s_);
    if (speed <= plausible_speed_mps(o.type)) return;
    o.implausible_gap_ends.push_back(static_cast<int>(tb));
    if (!g.first_absent) {
      g.first_absent = st;
      g.absent_from = ta + 1;
      g.absent_to = tb - 1;
      g.absent_speed_mps = speed;
    }
    ++g.absent;
  }

  void warn_gaps(const Obstacle& o, const Gaps& g) {
    if (g.first)
      warn(g.first, "obstacle " + std::to_string(o.id) + " skips time steps " + std::to_string(g.from) + "-" +
                        std::to_string(g.to) + " (" + std::to_string(g.missing) +
                        " missing in all); its states there are interpolated linearly");
    if (g.first_absent)
      warn(g.first_absent,
           "obstacle " + std::to_string(o.id) + " would move at " +
               std::to_string(static_cast<int>(std::lround(g.absent_speed_mps))) + " m/s across skipped time steps " +
               std::to_string(g.absent_from) + "-" + std::to_string(g.absent_to) + ", more than a " +
               to_string(o.type) + " can (" + std::to_string(static_cast<int>(plausible_speed_mps(o.type))) +
               " m/s); it is absent inside " + std::to_string(g.absent) + (g.absent == 1 ? " such gap" : " such gaps"));
  }

  Obstacle obstacle(pugi::xml_node n, std::optional<ObstacleRole> role) {
    Obstacle o;
    o.id = id_attr(n);
    o.line = line(n);
    if (!role) {  // 2018b: <obstacle><role>static|dynamic</role>
      std::string r = lower(std::string(trim(n.child("role").text().get())));
      if (r == "static") role = ObstacleRole::Static;
      else if (r == "dynamic") role = ObstacleRole::Dynamic;
      else if (r == "environment") role = ObstacleRole::Environment;
      else {
        role = n.child("trajectory") || n.child("occupancySet") ? ObstacleRole::Dynamic : ObstacleRole::Static;
        warn(n, "obstacle role \"" + r + "\" unknown; read as " + to_string(*role));
      }
    }
    o.role = *role;
    if (pugi::xml_node t = n.child("type")) o.type = obstacle_type(t);
    else warn(n, "obstacle has no <type>; read as unknown");
    o.shape = shape(need(n, "shape"), true);
    if (o.role == ObstacleRole::Environment) {
      // Environment obstacles (buildings) carry no state: they stand at time 0.
      o.initial_state.time_step = Interval{0, 0};
      o.initial_state.position = Vec2::Zero();
      o.initial_state.orientation_rad = Interval{0, 0};
      if (pugi::xml_node is = n.child("initialState")) o.initial_state = state(is, false);
      return o;
    }
    pugi::xml_node is = n.child("initialState");
    if (!is) fail(n, "obstacle " + std::to_string(o.id) + " has no <initialState> (initialstate missing)");
    o.initial_state = state(is, false);
    read_trajectory(n, o);
    if (pugi::xml_node os = n.child("occupancySet")) read_occupancies(os, o);
    return o;
  }

  void read_occupancies(pugi::xml_node os, Obstacle& o) {
    for (pugi::xml_node oc : os.children("occupancy")) {
      Occupancy occ;
      occ.time_step = time_interval(need(oc, "time"));
      occ.shape = shape(need(oc, "shape"), true);
      o.occupancy_set.push_back(std::move(occ));
    }
  }

  // <phantomObstacle id=...><occupancySet>...: commonroad-io's PhantomObstacle
  // (no type, no shape, no states).
  Obstacle phantom(pugi::xml_node n) {
    Obstacle o;
    o.id = id_attr(n);
    o.line = line(n);
    o.role = ObstacleRole::Dynamic;
    if (pugi::xml_node os = n.child("occupancySet")) read_occupancies(os, o);
    else warn(n, "phantom obstacle " + std::to_string(o.id) + " has no <occupancySet>");
    return o;
  }

  PlanningProblem planning_problem(pugi::xml_node n) {
    PlanningProblem p;
    p.id = id_attr(n);
    p.line = line(n);
    p.initial_state = state(need(n, "initialState"), false);
    for (pugi::xml_node g : n.children("goalState")) p.goal_states.push_back(state(g, true));
    if (p.goal_states.empty()) warn(n, "planning problem has no goal state");
    return p;
  }

  // Cross-references, checked once everything is read.
  void check_references(const Scenario& sc) {
    std::unordered_map<Id, const Lanelet*> ll;
    for (const Lanelet& l : sc.lanelets)
      if (!ll.emplace(l.id, &l).second) throw InputError(name_, l.line, "duplicate lanelet id " + std::to_string(l.id));
    std::unordered_set<Id> obs;
    for (const Obstacle& o : sc.obstacles)
      if (!obs.insert(o.id).second) throw InputError(name_, o.line, "duplicate obstacle id " + std::to_string(o.id));
    for (const Obstacle& o : sc.phantoms)
      if (!obs.insert(o.id).second) throw InputError(name_, o.line, "duplicate obstacle id " + std::to_string(o.id));
    std::unordered_set<Id> signs, lights;
    for (const TrafficSign& s : sc.traffic_signs)
      if (!signs.insert(s.id).second)
        throw InputError(name_, s.line, "duplicate traffic sign id " + std::to_string(s.id));
    for (const TrafficLight& s : sc.traffic_lights)
      if (!lights.insert(s.id).second)
        throw InputError(name_, s.line, "duplicate traffic light id " + std::to_string(s.id));
    std::unordered_set<Id> pps;
    for (const PlanningProblem& p : sc.planning_problems)
      if (!pps.insert(p.id).second)
        throw InputError(name_, p.line, "duplicate planning problem id " + std::to_string(p.id));

    for (const PendingRef& r : pending_refs_)
      if (!ll.count(r.id))
        throw InputError(name_, r.line, r.who + " refers to missing lanelet " + std::to_string(r.id));
    for (const Lanelet& l : sc.lanelets) {
      const std::string who = "lanelet " + std::to_string(l.id);
      for (Id r : l.traffic_signs)
        if (!signs.count(r))
          warnings_.push_back(
              InputError::format(name_, l.line, who + " refers to missing traffic sign " + std::to_string(r)));
      for (Id r : l.traffic_lights)
        if (!lights.count(r))
          warnings_.push_back(
              InputError::format(name_, l.line, who + " refers to missing traffic light " + std::to_string(r)));
    }
  }

  // Speed limits from traffic signs: 274 (Germany, km/h in the sign, m/s in
  // CommonRoad's additionalValue) and R2-1 (USA, likewise m/s in the file).
  void apply_speed_limits(Scenario& sc) {
    std::unordered_map<Id, const TrafficSign*> signs;
    for (const TrafficSign& s : sc.traffic_signs) signs.emplace(s.id, &s);
    for (Lanelet& l : sc.lanelets) {
      for (Id r : l.traffic_signs) {
        auto it = signs.find(r);
        if (it == signs.end()) continue;
        for (const TrafficSignElement& e : it->second->elements) {
          std::string id = e.sign_id;
          bool speed = id == "274" || id == "R2-1" || id == "DEU_274" || id == "USA_R2-1" || id.rfind("274", 0) == 0;
          if (!speed || e.additional_values.empty()) continue;
          double v = 0;
          if (parse_double(e.additional_values.front(), v) && std::isfinite(v) && v > 0)
            l.speed_limit_mps = l.speed_limit_mps ? std::min(*l.speed_limit_mps, v) : v;
        }
      }
    }
  }

  std::string name_;
  double dt_s_ = 0.1;  // the file's timeStepSize, for the speeds across skipped steps
  const ReaderLimits& limits_;
  const LineIndex& lines_;
  std::vector<std::string> warnings_;
  struct PendingRef {
    Id id;
    int line;
    std::string who;
  };
  std::vector<PendingRef> pending_refs_;
};

}  // namespace

Scenario read_commonroad_string(std::string_view xml, const std::string& name, const ReaderLimits& limits) {
  io_detail::check_xml_size(xml, name, limits.max_file_bytes);
  const LineIndex lines(xml);
  pugi::xml_document doc;
  io_detail::parse_xml_bounded(xml, name, limits.max_file_bytes, lines, doc);
  Reader r(name, limits, lines);
  return r.read(doc);
}

Scenario read_commonroad_file(const std::string& path, const ReaderLimits& limits) {
  return read_commonroad_string(io_detail::read_file_bounded(path, limits.max_file_bytes), path, limits);
}

}  // namespace umbra
