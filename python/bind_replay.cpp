// umbra.Replay: a scenario replayed step by step through the grid model
// (umbra::Replay, umbra/replay.hpp), the pipeline `umbra run` uses: the
// scenario's own obstacles (shape offsets applied), the caller's ego state.
#include <pybind11/stl.h>

#include <memory>

#include "bindings.hpp"
#include "convert.hpp"
#include "umbra/grid_occlusion.hpp"
#include "umbra/replay.hpp"
#include "umbra/route.hpp"
#include "umbra/safety.hpp"

namespace umbra {
namespace py_binding {
namespace {

// umbra::Replay keeps references to the scenario, the model and the safety
// module, and the model one to the network: all are owned here, declared in
// the order they are built, so they are destroyed after what refers to them.
struct PyReplay {
  std::shared_ptr<const Scenario> sc;
  std::shared_ptr<const RoadNetwork> net;
  std::unique_ptr<GridOcclusion> grid;
  std::unique_ptr<SafetyModule> safety;
  std::unique_ptr<Replay> replay;
};

std::unique_ptr<PyReplay> make_replay(std::shared_ptr<Scenario> sc, std::shared_ptr<RoadNetwork> net,
                                      const EngineConfig* cfg, bool safety) {
  const EngineConfig c = cfg ? *cfg : EngineConfig{};
  auto r = std::make_unique<PyReplay>();
  r->sc = sc;
  r->net = net;
  r->grid = std::make_unique<GridOcclusion>(*net, c, sc->dt_s, sc->file);
  // Phantoms need the ego's reference path: the first planning problem's
  // route, as `umbra run --ego route` uses.
  if (safety && !sc->planning_problems.empty()) {
    r->safety = std::make_unique<SafetyModule>(*r->grid, c.safety, sc->dt_s, sc->obstacles.size());
    const Route route = plan_route(*net, sc->planning_problems.front(), sc->file);
    r->safety->set_reference(route.reference, route.lanes);
  }
  r->replay = std::make_unique<Replay>(*sc, *r->grid, r->safety.get());
  return r;
}

py::dict replay_step(PyReplay& r, int t, const py::sequence& ego) {
  return result_dict(r.replay->step(t, ego_of(ego)), r.safety.get());
}

py::list replay_observations(const PyReplay& r) {
  py::list out;
  for (const Observation& o : r.replay->observations()) out.append(observation_dict(o));
  return out;
}

}  // namespace

void bind_replay(py::module_& m) {
  py::class_<PyReplay>(m, "Replay",
                       "A scenario replayed through the grid engine with its own obstacles (as `umbra run`), "
                       "with the safety assessment when safety is on and the scenario has a planning problem")
      .def(py::init(&make_replay), py::arg("scenario"), py::arg("network"), py::arg("config") = nullptr,
           py::arg("safety") = true,
           "network: RoadNetwork(scenario); the phantoms' reference path is the first planning problem's route")
      .def("step", &replay_step, py::arg("t"), py::arg("ego"),
           "One step at scenario time step t with ego [x, y, orientation, velocity]: the result dict of Engine.step")
      .def("observations", &replay_observations,
           "The last step's obstacles (slot = obstacle index, shape offsets applied), with 'visible'; obstacles "
           "absent at the step have length and width 0");
}

}  // namespace py_binding
}  // namespace umbra
