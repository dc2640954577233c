# python/: the `umbra` Python module (pybind11), built into build/python/.
# Use: PYTHONPATH=build/python /usr/bin/python3 -c "import umbra"
if(NOT pybind11_FOUND)
  find_package(pybind11 CONFIG REQUIRED)  # UMBRA_BUILD_PYTHON=ON given without it
endif()
# umbra_module.cpp holds PYBIND11_MODULE; each bind_*.cpp binds one class (or
# a few small related ones); convert.cpp converts Python objects.
pybind11_add_module(umbra_python
  umbra_module.cpp
  convert.cpp
  bind_scenario.cpp
  bind_road.cpp
  bind_config.cpp
  bind_engine.cpp
  bind_replay.cpp
)
set_target_properties(umbra_python PROPERTIES OUTPUT_NAME umbra
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
# umbra_core: scenario model, road, grid, replay, safety, Engine; umbra_io:
# the CommonRoad reader and the YAML configuration.
target_link_libraries(umbra_python PRIVATE umbra_core umbra_io umbra_options)
# The module is installed beside the package when a prefix is given
# (Debian's layout; set PYTHONPATH to it for another prefix).
set(UMBRA_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
    "Where `cmake --install` puts the umbra Python module, relative to the prefix")
install(TARGETS umbra_python LIBRARY DESTINATION ${UMBRA_PYTHON_INSTALL_DIR})
