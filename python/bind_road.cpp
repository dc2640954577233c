// umbra.RoadNetwork, umbra.Route and umbra.plan_route.
#include <pybind11/stl.h>

#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "convert.hpp"
#include "umbra/engine.hpp"
#include "umbra/error.hpp"
#include "umbra/road_network.hpp"
#include "umbra/route.hpp"

namespace umbra {
namespace py_binding {
namespace {

// The optional neighbour `key` (an id; None or missing: none) with its
// same-direction flag `key`_same_direction (None or missing: same), as the
// CommonRoad reader fills Lanelet::adjacent_left/right from adjacentLeft/Right
// and drivingDir.
std::optional<LaneletRef> neighbour_of(const py::dict& d, const std::string& key) {
  if (!d.contains(key) || d[key.c_str()].is_none()) return std::nullopt;
  LaneletRef r{py::cast<Id>(d[key.c_str()]), true};
  const std::string flag = key + "_same_direction";
  if (d.contains(flag) && !d[flag.c_str()].is_none()) r.same_direction = py::cast<bool>(d[flag.c_str()]);
  return r;
}

// 'type': one name or a list of names (a lanelet may have several, as in
// CommonRoad); default 'urban'.
std::vector<LaneletType> types_of(const py::dict& d) {
  if (!d.contains("type") || d["type"].is_none()) return {LaneletType::Urban};
  if (py::isinstance<py::str>(d["type"])) return {lanelet_type_from(py::cast<std::string>(d["type"]))};
  std::vector<LaneletType> out;
  for (const std::string& t : py::cast<std::vector<std::string>>(d["type"])) out.push_back(lanelet_type_from(t));
  if (out.empty()) out.push_back(LaneletType::Urban);
  return out;
}

// From dicts {id, left: N x 2, right: N x 2, successors=[], predecessors=[],
// adj_left=None, adj_left_same_direction=True, adj_right=None,
// adj_right_same_direction=True, type='urban'}.
std::shared_ptr<RoadNetwork> network_from_lanelets(const py::list& lanelets) {
  std::vector<Lanelet> ls;
  for (const py::handle h : lanelets) {
    const py::dict d = py::cast<py::dict>(h);
    Lanelet l;
    l.id = py::cast<Id>(d["id"]);
    l.left_bound = points_of(py::cast<Array>(d["left"]), "left");
    l.right_bound = points_of(py::cast<Array>(d["right"]), "right");
    if (d.contains("successors")) l.successors = py::cast<std::vector<Id>>(d["successors"]);
    if (d.contains("predecessors")) l.predecessors = py::cast<std::vector<Id>>(d["predecessors"]);
    l.adjacent_left = neighbour_of(d, "adj_left");
    l.adjacent_right = neighbour_of(d, "adj_right");
    l.types = types_of(d);
    ls.push_back(std::move(l));
  }
  return std::make_shared<RoadNetwork>(road_network_from_lanelets(std::move(ls)));
}

const Lane& lane_at(const RoadNetwork& n, int index) {
  if (index < 0 || static_cast<std::size_t>(index) >= n.size()) throw py::index_error("lane index out of range");
  return n.lane(index);
}

// A lane's links by lane index (None: no neighbour) and its types.
py::dict lane_links(const RoadNetwork& n, int index) {
  const Lane& l = lane_at(n, index);
  auto neighbour = [](int i) -> py::object { return i < 0 ? py::object(py::none()) : py::int_(i); };
  py::dict d;
  d["id"] = l.id;
  d["successors"] = l.successors;
  d["predecessors"] = l.predecessors;
  d["left"] = neighbour(l.left);
  d["left_same_direction"] = l.left_same_direction;
  d["right"] = neighbour(l.right);
  d["right_same_direction"] = l.right_same_direction;
  std::vector<std::string> types;
  for (LaneletType t : l.types) types.emplace_back(to_string(t));
  d["types"] = types;
  d["walkable"] = l.walkable;
  return d;
}

// A route from a pose to a goal point and/or goal lanelets (by id): a
// planning problem made of them, planned as a scenario's is. Neither goal:
// the straightest successor chain (300 m).
Route route_between(const RoadNetwork& net, const std::vector<double>& start,
                    const std::optional<std::vector<double>>& goal, const std::vector<Id>& goal_lanelets) {
  if (start.size() != 2 && start.size() != 3) throw std::invalid_argument("start must be (x, y) or (x, y, heading)");
  if (goal && goal->size() != 2) throw std::invalid_argument("goal must be (x, y)");
  PlanningProblem pp;
  pp.initial_state.position = Vec2(start[0], start[1]);
  if (start.size() == 3) pp.initial_state.orientation_rad = Interval{start[2], start[2]};
  if (goal || !goal_lanelets.empty()) {
    State g;
    if (goal) g.position = Vec2((*goal)[0], (*goal)[1]);
    g.position_lanelets = goal_lanelets;
    pp.goal_states.push_back(g);
  }
  return plan_route(net, pp, "plan_route");
}

}  // namespace

void bind_network(py::module_& m) {
  py::class_<RoadNetwork, std::shared_ptr<RoadNetwork>>(
      m, "RoadNetwork",
      "The road network: lanelets as lanes (indices 0 .. size-1) linked by successors and left/right neighbours, "
      "each with its own lane frame")
      .def(py::init([](const Scenario& s) { return std::make_shared<RoadNetwork>(s); }), py::arg("scenario"),
           "The road network of a Scenario's lanelets; raises InputError for unusable geometry")
      .def_static("from_lanelets", &network_from_lanelets, py::arg("lanelets"),
                  "From dicts {id, left: N x 2, right: N x 2 (bounds in driving direction), successors=[], "
                  "predecessors=[], adj_left=None, adj_left_same_direction=True, adj_right=None, "
                  "adj_right_same_direction=True, type='urban' (a name or a list of names)}; links by id, on one "
                  "side suffice. Raises InputError for duplicate ids, links to unknown ids, bad geometry")
      .def_property_readonly("size", &RoadNetwork::size, "Number of lanes (one per lanelet)")
      .def_property_readonly("warnings", &RoadNetwork::warnings,
                             "Usable but suspect geometry: list of 'FILE:LINE: what' (e.g. folded bounds)")
      .def(
          "lane_ids",
          [](const RoadNetwork& n) {
            std::vector<Id> ids;
            for (const Lane& l : n.lanes()) ids.push_back(l.id);
            return ids;
          },
          "The lanelet id of each lane index, as a list")
      .def(
          "index_of", [](const RoadNetwork& n, Id id) { return n.index_of(id); }, py::arg("lanelet_id"),
          "The lane index of a lanelet id, or None")
      .def("lane_links", &lane_links, py::arg("index"),
           "Lane `index`'s links as a dict: id, successors and predecessors (lane indices, made symmetric), left and "
           "right (neighbour lane index or None), left_same_direction, right_same_direction, types, walkable")
      .def(
          "lane_polygon", [](const RoadNetwork& n, int index) { return points_array(lane_at(n, index).polygon); },
          py::arg("index"), "Outline of lane `index` (left bound, then right bound reversed), N x 2");
}

void bind_route(py::module_& m) {
  py::class_<Route>(m, "Route", "A planned route: lane indices and the smooth reference path")
      .def_readonly("lanes", &Route::lanes, "Lane indices from start to goal (successors or lane changes)")
      .def_readonly("reaches_goal", &Route::reaches_goal,
                    "False when the route has no goal (an open route) or no route reaches it (see warning)")
      .def_readonly("warning", &Route::warning,
                    "'FILE:LINE: ...' when no route reaches the goal and the straightest chain is driven instead")
      .def_property_readonly(
          "length", [](const Route& r) { return r.reference.length(); }, "Length of the reference path (m)")
      .def_property_readonly(
          "points", [](const Route& r) { return points_array(r.reference.vertices()); },
          "The reference path's vertices, N x 2")
      .def(
          "pose",
          [](const Route& r, double s) {
            const Vec2 p = r.reference.point(s);
            return py::make_tuple(p.x(), p.y(), r.reference.heading(s));
          },
          py::arg("s"), "(x, y, heading) at arc length s")
      .def(
          "project",
          [](const Route& r, double x, double y) -> py::object {
            const auto f = r.reference.project(Vec2(x, y));
            if (!f) return py::none();
            return py::make_tuple(f->s, f->d);
          },
          py::arg("x"), py::arg("y"), "(s, d) of a point, or None");
  m.def(
      "plan_route",
      [](const RoadNetwork& net, const Scenario& s) {
        if (s.planning_problems.empty()) throw InputError(s.file, 0, "no planning problem");
        return plan_route(net, s.planning_problems.front(), s.file);
      },
      py::arg("network"), py::arg("scenario"), "Route of the scenario's first planning problem");
  m.def("plan_route", &route_between, py::arg("network"), py::arg("start"), py::arg("goal") = py::none(),
        py::arg("goal_lanelets") = std::vector<Id>{},
        "Route from start (x, y) or (x, y, heading) to a goal point (x, y) and/or goal lanelet ids, over successors "
        "and same-direction neighbours (a lane change costs 20 m), as for a scenario's planning problem; without a "
        "goal the straightest successor chain. Raises InputError when start lies on no lane or no route reaches the "
        "goal");
}

}  // namespace py_binding
}  // namespace umbra
