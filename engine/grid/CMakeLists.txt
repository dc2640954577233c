# engine/grid: the grid occlusion model: lane grids, ray-cast visibility, occlusion tracking.
target_sources(umbra_core PRIVATE
  src/cell_polygons.cpp
  src/grid_occlusion.cpp
  src/grid_reach.cpp
  src/grid_tracking.cpp
)
target_include_directories(umbra_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
