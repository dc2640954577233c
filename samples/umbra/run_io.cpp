#include "run_io.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "umbra/error.hpp"

namespace umbra::cli {
namespace {
// The ego drives at least this fast along the route, so a run with a
// standing initial state still moves.
constexpr double kMinRouteSpeedMps = 1.0;
// Rows beyond this many are rejected: the ego CSV is read whole.
constexpr std::size_t kMaxCsvRows = 10'000'000;
}  // namespace

std::string option_value(const std::vector<std::string>& args, std::size_t& i) {
  if (i + 1 >= args.size()) throw UsageError(args[i] + " needs a value");
  return args[++i];
}

double parse_number(const std::string& opt, const std::string& v, bool allow_inf) {
  if (allow_inf && (v == "inf" || v == "infinity")) return std::numeric_limits<double>::infinity();
  try {
    std::size_t pos = 0;
    const double d = std::stod(v, &pos);
    if (pos != v.size() || !std::isfinite(d)) throw std::invalid_argument("");
    return d;
  } catch (const std::exception&) {
    throw UsageError(opt + " needs a number, got '" + v + "'");
  }
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::min(v.size() - 1, i == 0 ? 0 : i - 1)];
}

EgoPath ego_along_route(const Scenario& sc, const RoadNetwork& net) {
  if (sc.planning_problems.empty())
    throw InputError(sc.file, 0, "no planning problem to take the ego from; give --ego FILE.csv");
  const PlanningProblem& pp = sc.planning_problems.front();
  Route r = plan_route(net, pp, sc.file);
  auto start = r.reference.project(*pp.initial_state.position);
  if (!start) throw InputError(sc.file, pp.initial_state.line, "initial state is off the route");
  const double v = std::max(kMinRouteSpeedMps, pp.initial_state.velocity_mps ? pp.initial_state.velocity_mps->mid() : 0.0);
  const int t0 = pp.initial_state.time_step ? static_cast<int>(pp.initial_state.time_step->lo) : 0;
  const int n = std::max(1, sc.last_step() - t0 + 1);
  EgoPath e;
  e.route = r.reference.vertices();
  for (int k = 0; k < n; ++k) {
    const double s = start->s + v * sc.dt_s * k;
    if (s > r.reference.length()) break;
    e.steps.push_back(t0 + k);
    e.states.push_back({r.reference.point(s), r.reference.heading(s), v});
  }
  return e;
}

EgoPath read_ego_csv(const std::string& path) {
  // Only regular files: a FIFO would block in open() until a writer comes.
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (!ec && std::filesystem::exists(st) && !std::filesystem::is_regular_file(st))
    throw InputError(path, 0, "cannot open ego CSV: not a regular file");
  std::ifstream in(path);
  if (!in) throw InputError(path, 0, "cannot open ego CSV");
  return read_ego_csv(in, path);
}

EgoPath read_ego_csv(std::istream& in, const std::string& path) {
  std::string line;
  if (!std::getline(in, line)) throw InputError(path, 1, "empty ego CSV (needs a header step,x,y,orientation,velocity)");
  auto split = [](const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string c;
    while (std::getline(ss, c, ',')) {
      while (!c.empty() && (c.back() == '\r' || c.back() == ' ')) c.pop_back();
      while (!c.empty() && c.front() == ' ') c.erase(0, 1);
      out.push_back(c);
    }
    return out;
  };
  std::map<std::string, std::size_t> col;
  auto head = split(line);
  for (std::size_t i = 0; i < head.size(); ++i) col[head[i]] = i;
  for (const char* k : {"step", "x", "y", "orientation", "velocity"})
    if (!col.count(k)) throw InputError(path, 1, std::string("ego CSV header lacks the column '") + k + "'");
  EgoPath e;
  int ln = 1, last = -1;
  while (std::getline(in, line)) {
    ++ln;
    if (line.empty() || line == "\r") continue;
    if (e.states.size() >= kMaxCsvRows) throw InputError(path, ln, "more than 10,000,000 rows");
    auto f = split(line);
    auto num = [&](const char* k) {
      const std::size_t i = col[k];
      if (i >= f.size()) throw InputError(path, ln, std::string("missing value for '") + k + "'");
      try {
        std::size_t pos = 0;
        double v = std::stod(f[i], &pos);
        if (pos != f[i].size()) throw std::invalid_argument("");
        if (!std::isfinite(v)) throw InputError(path, ln, std::string("'") + k + "' is not a finite number");
        return v;
      } catch (const InputError&) {
        throw;
      } catch (const std::exception&) {
        throw InputError(path, ln, std::string("'") + k + "' value '" + f[i] + "' is not a number");
      }
    };
    const double st = num("step");
    if (st != std::floor(st) || st < 0 || st > 1e7) throw InputError(path, ln, "step must be a whole number >= 0");
    if (static_cast<int>(st) <= last) throw InputError(path, ln, "steps must increase");
    last = static_cast<int>(st);
    const double x = num("x"), y = num("y");
    if (std::abs(x) > 1e8 || std::abs(y) > 1e8) throw InputError(path, ln, "absurd ego position");
    e.steps.push_back(last);
    e.states.push_back({Vec2(x, y), num("orientation"), num("velocity")});
  }
  if (in.bad()) throw InputError(path, ln, "read error");
  if (e.states.empty()) throw InputError(path, ln, "ego CSV has no rows");
  return e;
}

std::string json_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      o += b;
      continue;
    }
    o += c;
  }
  return o;
}

}  // namespace umbra::cli

#ifdef UMBRA_HAVE_RENDER
#include <cstdio>
#include <filesystem>

#include "render.hpp"
#include "umbra/geometry.hpp"

namespace umbra::cli {
namespace {
// Circles are drawn as polygons with this many vertices.
constexpr int kCircleVertices = 32;
// Frames show the sensor disc plus this margin.
constexpr double kFrameMarginM = 10.0;
}  // namespace

void write_step_frame(const std::string& out_dir, const Scenario& sc, const RoadNetwork& net, const GridEngine& eng,
                      const EgoPath& ego, int k, const StepResult& r) {
  write_scene_frame(out_dir, ego.steps[static_cast<std::size_t>(k)], grid_frame_scene(sc, net, eng, ego, k, r));
}

void write_scene_frame(const std::string& out_dir, int step, const render::FrameScene& f) {
  char name[64];
  std::snprintf(name, sizeof name, "step_%04d.png", step);
  render::write_frame_png((std::filesystem::path(out_dir) / "frames" / name).string(), f,
                          render::view_around(f, kFrameMarginM));
}

render::FrameScene base_frame_scene(const Scenario& sc, const RoadNetwork& net, const std::vector<char>& visible,
                                    const EgoPath& ego, int k, double sensor_range_m) {
  render::FrameScene f;
  for (const Lane& l : net.lanes()) {
    f.road_polygons.push_back(l.polygon);
    f.road_walkable.push_back(l.walkable);
  }
  const int t = ego.steps[static_cast<std::size_t>(k)];
  for (std::size_t i = 0; i < sc.obstacles.size(); ++i) {
    for (const ShapePrimitive& p : sc.obstacles[i].footprint_at(t)) {
      std::vector<Vec2> poly;
      if (p.kind == ShapePrimitive::Kind::Circle) {
        for (int j = 0; j < kCircleVertices; ++j) {
          const double a = 2 * M_PI * j / kCircleVertices;
          poly.push_back(p.center + p.radius_m * Vec2(std::cos(a), std::sin(a)));
        }
      } else {
        poly = primitive_outline(p);
      }
      f.obstacles.push_back(poly);
      f.obstacle_visible.push_back(i < visible.size() && visible[i]);
    }
  }
  const EgoState& e = ego.states[static_cast<std::size_t>(k)];
  f.ego_position = e.position;
  f.ego_heading_rad = e.orientation_rad;
  f.sensor_range_m = sensor_range_m;
  f.route = ego.route;
  return f;
}

render::FrameScene grid_frame_scene(const Scenario& sc, const RoadNetwork& net, const GridEngine& eng,
                                    const EgoPath& ego, int k, const StepResult& r) {
  render::FrameScene f = base_frame_scene(sc, net, eng.visible_obstacle(), ego, k, eng.config().sensor_range_m);
  const int t = ego.steps[static_cast<std::size_t>(k)];
  const EgoState& e = ego.states[static_cast<std::size_t>(k)];
  const double reach = eng.config().sensor_range_m + kFrameMarginM;
  for (const LaneGrid& g : eng.grids()) {
    const Box2& b = net.lane(g.lane).box;
    if (b.hi.x() < e.position.x() - reach || b.lo.x() > e.position.x() + reach || b.hi.y() < e.position.y() - reach ||
        b.lo.y() > e.position.y() + reach)
      continue;
    for (int rr = 0; rr < g.rows; ++rr)
      for (int c = 0; c < g.cols; ++c) {
        const bool vis = eng.visible(g, rr, c), occ = eng.occluded(g, rr, c);
        if (!vis && !occ) continue;
        auto q = eng.cell_corners(g, rr, c);
        render::Quad quad{{q[0], q[1], q[2], q[3]}};
        (vis ? f.visible_cells : f.occluded_cells).push_back(quad);
      }
  }
  char title[160];
  std::snprintf(title, sizeof title, "step %d  t=%.1f s  visible %.0f m2  occluded %.0f m2  obstacles seen %d", t,
                t * sc.dt_s, r.visible_area_m2, r.occluded_area_m2, r.visible_obstacles);
  f.title = title;
  return f;
}

}  // namespace umbra::cli
#endif
