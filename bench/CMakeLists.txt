# bench/: Google Benchmark programs; mirrors kernels/ and engine/.
add_executable(umbra_bench bench_main.cpp bench_kernels.cpp bench_latency.cpp bench_engine.cpp bench_risk.cpp bench_load.cpp bench_static.cpp bench_planning.cpp)
target_link_libraries(umbra_bench PRIVATE umbra_core umbra_io umbra_polygon umbra_options benchmark::benchmark)
target_compile_definitions(umbra_bench PRIVATE UMBRA_SHARED_DIR="${UMBRA_SHARED_DIR}")
