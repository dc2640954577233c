# Every dependency comes from a Debian package (cmake/debian-packages.txt).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(octomap REQUIRED)
find_package(TBB REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(nanoflann REQUIRED)
find_package(pugixml REQUIRED)
find_package(GEOS REQUIRED)
find_package(yaml-cpp REQUIRED)
# Lanelet2 maps in lat/lon (engine/io); PROJ's own CMake package, target PROJ::proj.
find_package(PROJ REQUIRED CONFIG)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 2.1 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
if(UMBRA_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(UMBRA_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

# octomap's package exports plain targets without include directories on some
# versions; wrap it in one target that carries them.
add_library(umbra_octomap INTERFACE)
# Installed too (as umbra::octomap, cmake/UmbraInstall.cmake): the static
# umbra_io links it privately, so its users link octomap's own target.
target_include_directories(umbra_octomap SYSTEM INTERFACE $<BUILD_INTERFACE:${OCTOMAP_INCLUDE_DIRS}>)
foreach(lib IN LISTS OCTOMAP_LIBRARIES)
  target_link_libraries(umbra_octomap INTERFACE $<BUILD_INTERFACE:${lib}>)
endforeach()
target_link_libraries(umbra_octomap INTERFACE $<INSTALL_INTERFACE:octomap>)
set_target_properties(umbra_octomap PROPERTIES EXPORT_NAME octomap)
