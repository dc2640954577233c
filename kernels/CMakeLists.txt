# kernels/: the hot loops as plain functions over flat arrays and spans.
add_library(umbra_kernels
  src/visibility.cpp
  src/bitgrid.cpp
  src/reach.cpp
  src/risk.cpp
  src/boundary.cpp
  src/chamfer.cpp
)
# `#pragma omp simd` in the risk kernel: vectorisation only, no OpenMP runtime.
# -fno-math-errno: sqrt must not set errno, or the loop cannot vectorise (no kernel reads errno).
target_compile_options(umbra_kernels PRIVATE -fopenmp-simd -fno-math-errno)
target_include_directories(umbra_kernels PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
# umbra_options (warnings, -march, sanitizers) applies to building umbra only,
# not to the installed package's users.
target_link_libraries(umbra_kernels PRIVATE $<BUILD_INTERFACE:umbra_options>)
add_library(umbra::kernels ALIAS umbra_kernels)
set_target_properties(umbra_kernels PROPERTIES EXPORT_NAME kernels)
