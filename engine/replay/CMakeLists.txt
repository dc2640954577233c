# engine/replay: a scenario replayed step by step through a model (Replay), and the ego's path.
target_sources(umbra_core PRIVATE
  src/ego_path.cpp
  src/replay.cpp
  src/scenario_outlines.cpp
)
target_include_directories(umbra_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
