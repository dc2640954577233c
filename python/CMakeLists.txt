# python/: the `umbra` Python module (pybind11), built into build/python/.
# Use: PYTHONPATH=build/python /usr/bin/python3 -c "import umbra"
if(NOT pybind11_FOUND)
  find_package(pybind11 CONFIG REQUIRED)  # UMBRA_BUILD_PYTHON=ON given without it
endif()
pybind11_add_module(umbra_python umbra_module.cpp)
set_target_properties(umbra_python PROPERTIES OUTPUT_NAME umbra
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(umbra_python PRIVATE umbra_engine umbra_options)
# The module is installed beside the package when a prefix is given
# (Debian's layout; set PYTHONPATH to it for another prefix).
set(UMBRA_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
    "Where `cmake --install` puts the umbra Python module, relative to the prefix")
install(TARGETS umbra_python LIBRARY DESTINATION ${UMBRA_PYTHON_INSTALL_DIR})
