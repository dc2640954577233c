# engine/occlusion: what every occlusion model provides (OcclusionModel) and its input, obstacle outlines.
target_sources(umbra_core PRIVATE
  src/occlusion_model.cpp
  src/outlines.cpp
  src/occupancy_segments.cpp
)
target_include_directories(umbra_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
