// umbra.RoadNetwork, umbra.Route and umbra.plan_route.
#include <pybind11/stl.h>

#include <memory>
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

// From dicts {id, left: N x 2, right: N x 2, successors=[], predecessors=[], type='urban'}.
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
    l.types.push_back(lanelet_type_from(d.contains("type") ? py::cast<std::string>(d["type"]) : "urban"));
    ls.push_back(std::move(l));
  }
  return std::make_shared<RoadNetwork>(road_network_from_lanelets(std::move(ls)));
}

}  // namespace

void bind_network(py::module_& m) {
  py::class_<RoadNetwork, std::shared_ptr<RoadNetwork>>(m, "RoadNetwork")
      .def(py::init([](const Scenario& s) { return std::make_shared<RoadNetwork>(s); }), py::arg("scenario"))
      .def_static("from_lanelets", &network_from_lanelets, py::arg("lanelets"),
                  "From dicts {id, left: N x 2, right: N x 2, successors=[], predecessors=[], type='urban'}")
      .def_property_readonly("size", &RoadNetwork::size)
      .def_property_readonly("warnings", &RoadNetwork::warnings)
      .def("lane_ids",
           [](const RoadNetwork& n) {
             std::vector<Id> ids;
             for (const Lane& l : n.lanes()) ids.push_back(l.id);
             return ids;
           })
      .def(
          "lane_polygon",
          [](const RoadNetwork& n, int index) {
            if (index < 0 || static_cast<std::size_t>(index) >= n.size())
              throw py::index_error("lane index out of range");
            return points_array(n.lane(index).polygon);
          },
          py::arg("index"), "Outline of lane `index` (left bound, then right bound reversed), N x 2");
}

void bind_route(py::module_& m) {
  py::class_<Route>(m, "Route", "A planned route: lane indices and the smooth reference path")
      .def_readonly("lanes", &Route::lanes)
      .def_readonly("reaches_goal", &Route::reaches_goal)
      .def_property_readonly("length", [](const Route& r) { return r.reference.length(); })
      .def_property_readonly("points", [](const Route& r) { return points_array(r.reference.vertices()); })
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
}

}  // namespace py_binding
}  // namespace umbra
