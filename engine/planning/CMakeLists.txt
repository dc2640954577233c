# engine/planning: the Frenet planner and the closed loop around the occlusion module.
target_sources(umbra_core PRIVATE
  src/closed_loop.cpp
  src/evaluate.cpp
  src/planner.cpp
  src/prediction.cpp
)
target_include_directories(umbra_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
