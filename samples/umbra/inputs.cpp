#include "inputs.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "options.hpp"
#include "umbra/error.hpp"
#include "umbra/obstacle_csv.hpp"
#include "umbra/occupancy_grid.hpp"
#include "umbra/octomap.hpp"
#include "umbra/point_cloud.hpp"

namespace umbra::cli {
namespace {

// The comma-separated numbers of `text`, or nullopt when there are not
// between `lo` and `hi` of them or one is not a finite number.
std::optional<std::vector<double>> numbers(const std::string& text, std::size_t lo, std::size_t hi) {
  std::vector<double> v;
  std::stringstream ss(text);
  for (std::string f; std::getline(ss, f, ',');) {
    char* end = nullptr;
    const double x = std::strtod(f.c_str(), &end);
    if (f.empty() || end != f.c_str() + f.size() || !std::isfinite(x)) return std::nullopt;
    v.push_back(x);
  }
  if (v.size() < lo || v.size() > hi || (!text.empty() && text.back() == ',')) return std::nullopt;
  return v;
}

CLI::Validator number_list(const std::string& option, const std::string& form, std::size_t lo, std::size_t hi) {
  return CLI::Validator(
      [=](const std::string& s) -> std::string {
        return numbers(s, lo, hi) ? "" : option + " takes " + form + " (numbers), got '" + s + "'";
      },
      form);
}

// "49.0,8.4" -> (49.0, 8.4) in range; nullopt otherwise.
std::optional<std::pair<double, double>> lat_lon(const std::string& s) {
  const auto v = numbers(s, 2, 2);
  if (!v || std::abs((*v)[0]) > 90.0 || std::abs((*v)[1]) > 180.0) return std::nullopt;
  return std::make_pair((*v)[0], (*v)[1]);
}

Id next_free_id(const Scenario& sc) {
  Id id = 0;
  for (const Lanelet& l : sc.lanelets) id = std::max(id, l.id);
  for (const Obstacle& o : sc.obstacles) id = std::max(id, o.id);
  for (const PlanningProblem& p : sc.planning_problems) id = std::max(id, p.id);
  for (const TrafficSign& s : sc.traffic_signs) id = std::max(id, s.id);
  for (const TrafficLight& l : sc.traffic_lights) id = std::max(id, l.id);
  for (const Intersection& i : sc.intersections) id = std::max(id, i.id);
  return id + 1;
}

State point_state(int step, const Vec2& p, double heading_rad, double velocity_mps) {
  State s;
  s.time_step = Interval{static_cast<double>(step), static_cast<double>(step)};
  s.position = p;
  s.orientation_rad = Interval{heading_rad, heading_rad};
  s.velocity_mps = Interval{velocity_mps, velocity_mps};
  return s;
}

State goal_state(const Vec2& centre, double radius_m) {
  State g;
  ShapePrimitive c;
  c.kind = ShapePrimitive::Kind::Circle;
  c.center = centre;
  c.radius_m = radius_m;
  g.position_shapes = {c};
  return g;
}

// The first planning problem, made when the scenario has none.
PlanningProblem& problem(Scenario& sc) {
  if (sc.planning_problems.empty()) {
    PlanningProblem p;
    p.id = next_free_id(sc);
    sc.planning_problems.push_back(p);
  }
  return sc.planning_problems.front();
}

// --ego-obstacle: the obstacle leaves the scenario and becomes the ego path
// (and the planning problem's start and goal where the file gives none).
EgoPath take_ego_obstacle(Scenario& sc, Id id) {
  const auto it = std::find_if(sc.obstacles.begin(), sc.obstacles.end(), [&](const Obstacle& o) { return o.id == id; });
  if (it == sc.obstacles.end())
    throw InputError(sc.file, 0, "--ego-obstacle " + std::to_string(id) + ": no such obstacle");
  if (it->role != ObstacleRole::Dynamic || !it->pose_at(it->first_step()))
    throw InputError(sc.file, it->line,
                     "--ego-obstacle " + std::to_string(id) + ": not a dynamic obstacle with a trajectory");
  EgoPath e;
  for (int t = it->first_step(); t <= it->last_step(); ++t)
    if (const auto p = it->pose_at(t)) {
      e.steps.push_back(t);
      e.states.push_back({p->position, p->orientation_rad, p->velocity_mps});
    }
  for (const EgoState& s : e.states) e.route.push_back(s.position);
  if (sc.planning_problems.empty()) {
    PlanningProblem& pp = problem(sc);
    const EgoState& a = e.states.front();
    pp.initial_state = point_state(e.steps.front(), a.position, a.orientation_rad, a.velocity_mps);
    pp.goal_states = {goal_state(e.states.back().position, kDefaultGoalRadiusM)};
  }
  sc.obstacles.erase(it);
  return e;
}

void apply_start_goal(Scenario& sc, const InputOptions& in) {
  if (!in.start.empty()) {
    const std::vector<double> v = *numbers(in.start, 4, 4);
    problem(sc).initial_state = point_state(0, Vec2(v[0], v[1]), v[2], v[3]);
  }
  if (!in.goal.empty()) {
    const std::vector<double> v = *numbers(in.goal, 2, 3);
    problem(sc).goal_states = {goal_state(Vec2(v[0], v[1]), v.size() == 3 ? v[2] : kDefaultGoalRadiusM)};
  }
  if (in.start.empty() && in.goal.empty()) return;
  if (!sc.planning_problems.front().initial_state.position)
    throw InputError(sc.file, 0,
                     "--goal without a start: the file has no planning problem (give --start x,y,heading,velocity)");
  if (sc.planning_problems.front().goal_states.empty())
    throw InputError(sc.file, 0, "--start without a goal: the file has no planning problem (give --goal x,y[,radius])");
}

}  // namespace

void MapOptions::add_to(CLI::App& app) {
  app.add_option("--origin", origin)
      ->check(CLI::Validator(
          [](const std::string& s) -> std::string {
            return lat_lon(s) ? "" : "--origin takes LAT,LON in degrees, got '" + s + "'";
          },
          "LAT,LON"));
  app.add_option("--projection", projection)->check(CLI::IsMember({"auto", "local", "utm"}));
}

ScenarioFileOptions MapOptions::file_options() const {
  ScenarioFileOptions opt;
  if (!origin.empty()) opt.lanelet2.origin_latlon_deg = lat_lon(origin);
  using P = Lanelet2Options::Projection;
  opt.lanelet2.projection = projection == "utm" ? P::Utm : projection == "local" ? P::Local : P::Auto;
  return opt;
}

void InputOptions::add_to(CLI::App& app) {
  map.add_to(app);
  app.add_option("--obstacles", obstacles);
  app.add_option("--ego-obstacle", ego_obstacle)->check(whole_number(-(1LL << 53), 1LL << 53));
  app.add_option("--occluder-map", occluder_map);
  app.add_option("--occupancy-grid", occupancy_grid);
  app.add_option("--point-cloud", point_cloud);
  app.add_option("--start", start)->check(number_list("--start", "x,y,heading,velocity", 4, 4));
  app.add_option("--goal", goal)->check(number_list("--goal", "x,y[,radius]", 2, 3));
}

const char* InputOptions::help() {
  return "  --origin LAT,LON       Lanelet2 maps in lat/lon: the projection's origin (degrees;\n"
         "                         default the first node)\n"
         "  --projection P         auto (local_x/local_y tags when every lanelet node has\n"
         "                         them, else local), local (transverse Mercator) or utm\n"
         "  --obstacles FILE.csv   more obstacles: an object list over time\n"
         "                         (step,id,type,x,y,orientation,length,width,velocity)\n"
         "  --ego-obstacle ID      the scenario's obstacle ID is the ego: it leaves the\n"
         "                         obstacles (occludes nothing, cannot be hit); run and\n"
         "                         compare follow its trajectory\n"
         "  --occluder-map FILE.bt static occluders from an OctoMap\n"
         "  --occupancy-grid FILE.yaml\n"
         "                         static occluders from an occupancy grid (ROS map_server\n"
         "                         YAML and its PGM image)\n"
         "  --point-cloud FILE.pcd static occluders from a point cloud (points within\n"
         "                         occluder_band_m of sensor_height_m)\n"
         "  --start X,Y,HEADING,V  the ego's start (m, rad, m/s; replaces the file's)\n"
         "  --goal X,Y[,RADIUS]    the goal: a disc (m; default radius 2)\n";
}

std::string with_input_help(const char* help) {
  std::string h = help;
  const std::size_t at = h.find("%s");
  if (at != std::string::npos) h.replace(at, 2, InputOptions::help());
  return h;
}

Inputs load_inputs(const std::string& file, const InputOptions& in, const EngineConfig& cfg) {
  Inputs r;
  ScenarioFile f = read_scenario_file(file, in.map.file_options());
  r.scenario = std::move(f.scenario);
  r.static_segments = std::move(f.occluder_segments);
  Scenario& sc = r.scenario;
  if (!in.obstacles.empty()) add_obstacles(sc, read_obstacle_csv(in.obstacles, sc.warnings), in.obstacles);
  if (in.ego_obstacle) r.ego_path = take_ego_obstacle(sc, *in.ego_obstacle);
  apply_start_goal(sc, in);
  auto add = [&](const std::vector<std::array<Vec2, 2>>& seg) {
    r.static_segments.insert(r.static_segments.end(), seg.begin(), seg.end());
  };
  if (!in.occluder_map.empty()) add(octomap_segments(in.occluder_map, cfg.sensor_height_m, cfg.occluder_band_m));
  if (!in.occupancy_grid.empty()) add(occupancy_grid_file_segments(in.occupancy_grid));
  if (!in.point_cloud.empty()) {
    PointCloudOptions pc;
    pc.sensor_height_m = cfg.sensor_height_m;
    pc.band_m = cfg.occluder_band_m;
    add(point_cloud_file_segments(in.point_cloud, pc));
  }
  return r;
}

}  // namespace umbra::cli
