# engine/: the domain (scenario, road network, lane frames, grids, tracking)
add_library(umbra_engine
  src/commonroad_reader.cpp
  src/scenario.cpp
  src/geometry.cpp
  src/curvilinear_frame.cpp
  src/lane_frame.cpp
  src/road_network.cpp
  src/route.cpp
  src/grid_engine.cpp
  src/polygon_engine.cpp
  src/occluders.cpp
  src/config.cpp
  src/safety.cpp
  src/risk.cpp
  src/planner.cpp
  src/engine.cpp
)
add_library(umbra::engine ALIAS umbra_engine)
# Installed as umbra::engine (cmake/UmbraInstall.cmake).
set_target_properties(umbra_engine PROPERTIES EXPORT_NAME engine)
target_include_directories(umbra_engine PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(umbra_engine
  PUBLIC Eigen3::Eigen umbra_kernels
  PRIVATE $<BUILD_INTERFACE:umbra_options> pugixml::pugixml nanoflann::nanoflann TBB::tbb yaml-cpp umbra_octomap GEOS::geos_c)
