# engine/road: the scenario model and the road: lanelets, lane frames, the road network, routes, planar geometry.
target_sources(umbra_core PRIVATE
  src/curvilinear_frame.cpp
  src/geometry.cpp
  src/lane_frame.cpp
  src/road_network.cpp
  src/route.cpp
  src/scenario.cpp
)
target_include_directories(umbra_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
