#include "umbra/obstacle_csv.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include "csv_table.hpp"
#include "umbra/error.hpp"

namespace umbra {
namespace {

// Size changes below this between rows of one obstacle are jitter, not news.
constexpr double kShapeChangeToleranceM = 0.05;

// One row: the obstacle's state at a step and its shape then.
struct Row {
  int step = 0, line = 0;
  State state;
  ShapePrimitive shape;
};

ShapePrimitive polygon_shape(const csv::Table& t, const std::string& text, const ObstacleCsvLimits& lim) {
  ShapePrimitive p;
  p.kind = ShapePrimitive::Kind::Polygon;
  for (const std::string& v : csv::split(text, ';')) {
    if (v.empty()) continue;
    const std::vector<std::string> xy = csv::split(v, ' ');
    double x = 0, y = 0;
    std::size_t nx = 0, ny = 0;
    try {
      if (xy.size() != 2) throw std::invalid_argument("");
      x = std::stod(xy[0], &nx);
      y = std::stod(xy[1], &ny);
    } catch (const std::exception&) {
      throw InputError(t.name(), t.line(), "polygon vertex '" + v + "' is not \"x y\"");
    }
    if (nx != xy[0].size() || ny != xy[1].size() || !std::isfinite(x) || !std::isfinite(y) ||
        std::abs(x) > lim.max_abs_coordinate_m || std::abs(y) > lim.max_abs_coordinate_m)
      throw InputError(t.name(), t.line(), "polygon vertex '" + v + "' is not a usable \"x y\"");
    if (p.points.size() >= lim.max_polygon_vertices)
      throw InputError(t.name(), t.line(),
                       "polygon with more than " + std::to_string(lim.max_polygon_vertices) + " vertices");
    p.points.emplace_back(x, y);
  }
  if (p.points.size() < 3) throw InputError(t.name(), t.line(), "polygon needs at least 3 vertices");
  return p;
}

// The row's shape: polygon, circle (radius > 0) or the length x width box.
ShapePrimitive row_shape(const csv::Table& t, const ObstacleCsvLimits& lim) {
  if (t.has("polygon") && !t.text("polygon").empty()) return polygon_shape(t, t.text("polygon"), lim);
  ShapePrimitive s;
  const double radius = t.has("radius") && !t.text("radius").empty() ? t.number("radius") : 0.0;
  if (radius < 0) throw InputError(t.name(), t.line(), "'radius' must not be negative");
  if (radius > 0) {
    s.kind = ShapePrimitive::Kind::Circle;
    s.radius_m = radius;
    return s;
  }
  s.length_m = t.number("length");
  s.width_m = t.number("width");
  if (!(s.length_m > 0) || !(s.width_m > 0))
    throw InputError(t.name(), t.line(), "length and width must be positive (or give a radius or a polygon)");
  return s;
}

Row read_row(const csv::Table& t, const ObstacleCsvLimits& lim) {
  Row r;
  r.line = t.line();
  r.step = static_cast<int>(t.whole("step", 0, lim.max_time_step));
  const double x = t.number("x"), y = t.number("y");
  if (std::abs(x) > lim.max_abs_coordinate_m || std::abs(y) > lim.max_abs_coordinate_m)
    throw InputError(t.name(), t.line(), "absurd obstacle position");
  const double th = t.number("orientation"), v = t.number("velocity");
  r.state.time_step = Interval{static_cast<double>(r.step), static_cast<double>(r.step)};
  r.state.position = Vec2(x, y);
  r.state.orientation_rad = Interval{th, th};
  r.state.velocity_mps = Interval{v, v};
  r.state.line = r.line;
  r.shape = row_shape(t, lim);
  return r;
}

bool same_size(const ShapePrimitive& a, const ShapePrimitive& b) {
  if (a.kind != b.kind) return false;
  if (a.kind == ShapePrimitive::Kind::Polygon) return a.points == b.points;
  return std::abs(a.length_m - b.length_m) <= kShapeChangeToleranceM &&
         std::abs(a.width_m - b.width_m) <= kShapeChangeToleranceM &&
         std::abs(a.radius_m - b.radius_m) <= kShapeChangeToleranceM;
}

// The obstacle of one id from its rows (in file order, steps increasing).
Obstacle make_obstacle(Id id, ObstacleType type, const std::vector<Row>& rows, const std::string& name,
                       std::vector<std::string>& warnings) {
  Obstacle o;
  o.id = id;
  o.type = type;
  o.line = rows.front().line;
  o.role = rows.size() == 1 ? ObstacleRole::Static : ObstacleRole::Dynamic;
  o.initial_state = rows.front().state;
  ShapePrimitive shape = rows.front().shape;
  bool size_warned = false;
  long long missing = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const Row& r = rows[i];
    o.trajectory.push_back(r.state);
    missing += r.step - rows[i - 1].step - 1;
    if (same_size(r.shape, shape)) continue;
    if (!size_warned)
      warnings.push_back(InputError::format(
          name, r.line, "obstacle " + std::to_string(id) + " changes its shape; the largest box is kept"));
    size_warned = true;
    if (r.shape.kind == ShapePrimitive::Kind::Rectangle && shape.kind == ShapePrimitive::Kind::Rectangle) {
      shape.length_m = std::max(shape.length_m, r.shape.length_m);
      shape.width_m = std::max(shape.width_m, r.shape.width_m);
    }
  }
  if (missing > 0)
    warnings.push_back(InputError::format(name, o.line,
                                          "obstacle " + std::to_string(id) + " skips " + std::to_string(missing) +
                                              " time steps between its rows; they are interpolated"));
  o.shape = {shape};
  return o;
}

}  // namespace

std::vector<Obstacle> read_obstacle_csv(std::istream& in, const std::string& name, std::vector<std::string>& warnings,
                                        const ObstacleCsvLimits& lim) {
  csv::Table t(in, name, "obstacle CSV", {"step", "id", "type", "x", "y", "orientation", "length", "width", "velocity"},
               lim.max_rows);
  std::map<Id, std::pair<ObstacleType, std::vector<Row>>> by_id;
  while (t.next()) {
    const Id id = t.whole("id", -(1LL << 53), 1LL << 53);
    auto it = by_id.find(id);
    if (it == by_id.end()) {
      if (by_id.size() >= lim.max_obstacles)
        throw InputError(name, t.line(), "more than " + std::to_string(lim.max_obstacles) + " obstacles");
      const std::string& tn = t.text("type");
      std::optional<ObstacleType> type = obstacle_type_from_string(tn);
      if (!type)
        warnings.push_back(InputError::format(name, t.line(), "unknown obstacle type \"" + tn + "\" read as unknown"));
      it = by_id.emplace(id, std::make_pair(type.value_or(ObstacleType::Unknown), std::vector<Row>{})).first;
    }
    Row r = read_row(t, lim);
    std::vector<Row>& rows = it->second.second;
    if (!rows.empty() && r.step <= rows.back().step)
      throw InputError(name, t.line(),
                       "obstacle " + std::to_string(id) + ": steps must increase (step " + std::to_string(r.step) +
                           " after " + std::to_string(rows.back().step) + ")");
    rows.push_back(std::move(r));
  }
  if (by_id.empty()) throw InputError(name, t.line(), "obstacle CSV has no rows");
  std::vector<Obstacle> out;
  out.reserve(by_id.size());
  for (const auto& [id, tr] : by_id) out.push_back(make_obstacle(id, tr.first, tr.second, name, warnings));
  return out;
}

std::vector<Obstacle> read_obstacle_csv(const std::string& path, std::vector<std::string>& warnings,
                                        const ObstacleCsvLimits& lim) {
  std::ifstream in = csv::open_input(path, "obstacle CSV");
  return read_obstacle_csv(in, path, warnings, lim);
}

void add_obstacles(Scenario& sc, std::vector<Obstacle> extra, const std::string& extra_file) {
  for (const Obstacle& o : extra)
    if (const Obstacle* old = sc.find_obstacle(o.id))
      throw InputError(extra_file, o.line,
                       "obstacle id " + std::to_string(o.id) + " is already used in " + sc.file + " (line " +
                           std::to_string(old->line) + ")");
  for (Obstacle& o : extra) sc.obstacles.push_back(std::move(o));
}

}  // namespace umbra
