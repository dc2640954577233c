# python/: the `umbra` Python package. The compiled part is the extension
# `umbra._umbra` (pybind11); python/umbra/ holds the package around it
# (__init__.py re-exporting it, the commonroad-io adapter, type stubs,
# py.typed). Both are arranged in build/python/umbra/, so
#   PYTHONPATH=build/python /usr/bin/python3 -c "import umbra"
# works from the CMake tree. setup.py (pip install ., python3 -m build) builds
# the same target and packs the same files (docs/python.md).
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
  bind_static.cpp
  bind_evaluate.cpp
)
set(UMBRA_PYTHON_PACKAGE_DIR ${CMAKE_BINARY_DIR}/python/umbra)
set_target_properties(umbra_python PROPERTIES OUTPUT_NAME _umbra
                      LIBRARY_OUTPUT_DIRECTORY ${UMBRA_PYTHON_PACKAGE_DIR})
# umbra_core: scenario model, road, grid, replay, safety, Engine; umbra_io:
# the CommonRoad reader and the YAML configuration.
target_link_libraries(umbra_python PRIVATE umbra_core umbra_io umbra_options)
# umbra.__version__ (setup.py reads the same project version).
target_compile_definitions(umbra_python PRIVATE UMBRA_VERSION="${PROJECT_VERSION}")
# The package's pure-Python files, copied beside the extension whenever they
# change (building umbra_python copies them too).
set(UMBRA_PYTHON_FILES __init__.py commonroad_io.py sweep.py _umbra.pyi py.typed)
set(_umbra_python_copies)
foreach(f IN LISTS UMBRA_PYTHON_FILES)
  add_custom_command(OUTPUT ${UMBRA_PYTHON_PACKAGE_DIR}/${f}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/umbra/${f}
                             ${UMBRA_PYTHON_PACKAGE_DIR}/${f}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/umbra/${f} VERBATIM)
  list(APPEND _umbra_python_copies ${UMBRA_PYTHON_PACKAGE_DIR}/${f})
endforeach()
add_custom_target(umbra_python_files ALL DEPENDS ${_umbra_python_copies})
add_dependencies(umbra_python umbra_python_files)
# `cmake --install` puts the package beside Debian's (set PYTHONPATH to it
# for another prefix).
set(UMBRA_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
    "Where `cmake --install` puts the umbra Python package, relative to the prefix")
install(TARGETS umbra_python LIBRARY DESTINATION ${UMBRA_PYTHON_INSTALL_DIR}/umbra)
list(TRANSFORM UMBRA_PYTHON_FILES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/umbra/ OUTPUT_VARIABLE _umbra_python_sources)
install(FILES ${_umbra_python_sources} DESTINATION ${UMBRA_PYTHON_INSTALL_DIR}/umbra)
