# engine/safety: tracked obstacles, phantoms, their predictions and the collision risk of trajectories.
target_sources(umbra_core PRIVATE
  src/risk.cpp
  src/safety.cpp
  src/phantom_vehicles.cpp
  src/phantom_pedestrians.cpp
)
target_include_directories(umbra_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
