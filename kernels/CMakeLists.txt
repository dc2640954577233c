# kernels/: the hot loops as plain functions over flat arrays and spans.
add_library(umbra_kernels
  src/visibility.cpp
  src/bitgrid.cpp
)
target_include_directories(umbra_kernels PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(umbra_kernels PRIVATE umbra_options)
