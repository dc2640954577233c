# engine/polygon: the exact-polygon variant of the method on GEOS (PolygonOcclusion).
target_sources(umbra_polygon PRIVATE
  src/polygon_occlusion.cpp
)
target_include_directories(umbra_polygon PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
