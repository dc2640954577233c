#include "umbra/commonroad_writer.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <pugixml.hpp>

#include "umbra/error.hpp"

namespace umbra {
namespace {

// Shortest text that reads back as the same double.
std::string num(double v) {
  char b[32];
  const auto r = std::to_chars(b, b + sizeof b, v);
  return std::string(b, r.ptr);
}

void add_value(pugi::xml_node parent, const char* name, double v) {
  parent.append_child(name).append_child("exact").text().set(num(v).c_str());
}

void add_time(pugi::xml_node parent, int step) { parent.append_child("time").append_child("exact").text().set(step); }

void add_point(pugi::xml_node parent, const char* name, double x, double y) {
  pugi::xml_node p = parent.append_child(name);
  p.append_child("x").text().set(num(x).c_str());
  p.append_child("y").text().set(num(y).c_str());
}

void add_rectangle(pugi::xml_node shape, const ExportedAgent& a, const Obstacle::Pose& p) {
  pugi::xml_node r = shape.append_child("rectangle");
  r.append_child("length").text().set(num(a.length_m).c_str());
  r.append_child("width").text().set(num(a.width_m).c_str());
  add_point(r, "center", p.position.x(), p.position.y());
  r.append_child("orientation").text().set(num(p.orientation_rad).c_str());
}

// The largest numeric id attribute anywhere in the document (ids are shared
// by lanelets, obstacles, signs and planning problems).
Id max_id(const pugi::xml_document& doc) {
  Id m = 0;
  for (pugi::xpath_node n : doc.select_nodes("//*[@id]")) {
    const char* s = n.node().attribute("id").value();
    char* end = nullptr;
    const long long v = std::strtoll(s, &end, 10);
    if (end != s) m = std::max<Id>(m, static_cast<Id>(v));
  }
  return m;
}

void add_phantom(pugi::xml_node root, Id id, const ExportedAgent& a) {
  pugi::xml_node n = root.append_child("phantomObstacle");
  n.append_attribute("id") = static_cast<long long>(id);
  pugi::xml_node set = n.append_child("occupancySet");
  const std::size_t steps = a.poses.empty() ? 0 : a.poses.front().size();
  for (std::size_t k = 0; k < steps; ++k) {
    pugi::xml_node occ = set.append_child("occupancy");
    pugi::xml_node shape = occ.append_child("shape");
    for (const auto& pred : a.poses)
      if (k < pred.size()) add_rectangle(shape, a, pred[k]);
    add_time(occ, a.first_step + static_cast<int>(k));
  }
}

void add_state(pugi::xml_node parent, const char* name, const Obstacle::Pose& p, int step) {
  pugi::xml_node s = parent.append_child(name);
  add_point(s.append_child("position"), "point", p.position.x(), p.position.y());
  add_value(s, "orientation", p.orientation_rad);
  add_time(s, step);
  add_value(s, "velocity", p.velocity_mps);
}

void add_tracked(pugi::xml_node root, Id id, const ExportedAgent& a) {
  if (a.poses.empty() || a.poses.front().empty()) return;
  const auto& pred = a.poses.front();
  pugi::xml_node n = root.append_child("dynamicObstacle");
  n.append_attribute("id") = static_cast<long long>(id);
  n.append_child("type").text().set(to_string(a.type));
  pugi::xml_node r = n.append_child("shape").append_child("rectangle");
  r.append_child("length").text().set(num(a.length_m).c_str());
  r.append_child("width").text().set(num(a.width_m).c_str());
  add_state(n, "initialState", pred[0], a.first_step);
  if (pred.size() < 2) return;
  pugi::xml_node traj = n.append_child("trajectory");
  for (std::size_t k = 1; k < pred.size(); ++k) add_state(traj, "state", pred[k], a.first_step + static_cast<int>(k));
}

}  // namespace

namespace {

void add_agents(pugi::xml_document& doc, const std::string& name, const std::vector<ExportedAgent>& phantoms,
                const std::vector<ExportedAgent>& tracked, std::ostream& out) {
  pugi::xml_node root = doc.child("commonRoad");
  if (!root) throw InputError(name, 0, "no <commonRoad> root element");
  const Id last = max_id(doc);
  const std::size_t count = phantoms.size() + tracked.size();
  if (last > std::numeric_limits<Id>::max() - static_cast<Id>(count))
    throw InputError(name, 0, "no ids left after the largest id in the file for " + std::to_string(count) + " agents");
  Id next = last + 1;
  for (const ExportedAgent& a : phantoms) add_phantom(root, next++, a);
  for (const ExportedAgent& a : tracked) add_tracked(root, next++, a);
  doc.save(out, "  ", pugi::format_default, pugi::encoding_utf8);
}

}  // namespace

void write_commonroad_export(std::ostream& out, const std::string& source_file,
                             const std::vector<ExportedAgent>& phantoms, const std::vector<ExportedAgent>& tracked) {
  pugi::xml_document doc;
  const pugi::xml_parse_result res = doc.load_file(source_file.c_str(), pugi::parse_default | pugi::parse_comments);
  if (!res) throw InputError(source_file, 0, std::string("cannot read the scenario again: ") + res.description());
  add_agents(doc, source_file, phantoms, tracked, out);
}

void write_commonroad_export_string(std::ostream& out, std::string_view source_xml, const std::string& name,
                                    const std::vector<ExportedAgent>& phantoms,
                                    const std::vector<ExportedAgent>& tracked) {
  pugi::xml_document doc;
  const pugi::xml_parse_result res =
      doc.load_buffer(source_xml.data(), source_xml.size(), pugi::parse_default | pugi::parse_comments);
  if (!res) throw InputError(name, 0, std::string("cannot read the scenario again: ") + res.description());
  add_agents(doc, name, phantoms, tracked, out);
}

void write_commonroad_solution(std::ostream& out, const SolutionTrajectory& t) {
  pugi::xml_document doc;
  pugi::xml_node decl = doc.append_child(pugi::node_declaration);
  decl.append_attribute("version") = "1.0";
  decl.append_attribute("encoding") = "utf-8";
  pugi::xml_node root = doc.append_child("CommonRoadSolution");
  const std::string id = t.vehicle + ":" + t.cost_function + ":" + t.scenario_id + ":" + t.version;
  root.append_attribute("benchmark_id") = id.c_str();
  if (t.computation_time_s > 0) root.append_attribute("computation_time") = num(t.computation_time_s).c_str();
  pugi::xml_node traj = root.append_child("ksTrajectory");
  traj.append_attribute("planningProblem") = static_cast<long long>(t.planning_problem);
  const std::size_t n = t.time_steps.size();
  for (std::size_t i = 0; i < n; ++i) {
    // Curvature to the next state (the last state keeps its predecessor's).
    const std::size_t a = i + 1 < n ? i : (i > 0 ? i - 1 : i), b = std::min(a + 1, n - 1);
    const double ds = std::hypot(t.x[b] - t.x[a], t.y[b] - t.y[a]);
    const double dh = std::remainder(t.orientation_rad[b] - t.orientation_rad[a], 2 * M_PI);
    const double kappa = ds > 1e-6 ? dh / ds : 0.0;
    pugi::xml_node s = traj.append_child("ksState");
    s.append_child("x").text().set(num(t.x[i]).c_str());
    s.append_child("y").text().set(num(t.y[i]).c_str());
    s.append_child("steeringAngle").text().set(num(std::atan(t.wheelbase_m * kappa)).c_str());
    s.append_child("velocity").text().set(num(t.velocity_mps[i]).c_str());
    s.append_child("orientation").text().set(num(t.orientation_rad[i]).c_str());
    s.append_child("time").text().set(t.time_steps[i]);
  }
  doc.save(out, "  ", pugi::format_default, pugi::encoding_utf8);
}

}  // namespace umbra
