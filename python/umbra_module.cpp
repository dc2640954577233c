// Python extension `umbra._umbra` (pybind11, NumPy), re-exported by the
// package `umbra` (python/umbra/__init__.py): CommonRoad files, road networks,
// the embedding Engine (umbra/engine.hpp), the scenario Replay
// (umbra/replay.hpp), cells as arrays, phantoms and their predictions, risk
// of trajectory arrays. docs/api.md documents it. One file a bound class
// (bind_*.cpp, declared in bindings.hpp); conversions in convert.hpp.
//
// Errors: umbra::InputError becomes umbra.InputError (a ValueError) with the
// same message; std::invalid_argument and std::length_error become
// ValueError, std::out_of_range IndexError (pybind11's translation).
#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "umbra/error.hpp"

namespace py = pybind11;

PYBIND11_MODULE(_umbra, m) {
  using namespace umbra::py_binding;
  m.doc() =
      "umbra's compiled core (pybind11): occlusion-aware visibility, occlusion tracking, phantoms and risk. "
      "Import the package `umbra`, which re-exports every name (docs/python.md).";
  m.attr("__version__") = UMBRA_VERSION;
  py::register_exception<umbra::InputError>(m, "InputError", PyExc_ValueError).attr("__doc__") =
      "Unusable input (a file, a configuration, a road network, an ego state), a ValueError; its message is the "
      "C++ one, 'FILE:LINE: what', the text the umbra program prints after 'error: '";
  bind_scenario(m);
  bind_network(m);
  bind_route(m);
  bind_config(m);
  bind_engine(m);
  bind_replay(m);
  bind_static(m);
  bind_evaluate(m);
}
