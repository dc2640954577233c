# fuzz/: libFuzzer targets for every input entry point (UMBRA_FUZZ=ON, clang).
# Each target is a program: `fuzz_X CORPUS_DIR... -max_total_time=N` fuzzes,
# `fuzz_X FILE...` replays inputs (a crash reproducer, or a whole corpus).
set(UMBRA_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
function(umbra_fuzz_target name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE umbra_core umbra_io umbra_options)
  target_compile_options(${name} PRIVATE ${UMBRA_FUZZ_FLAGS})
  target_link_options(${name} PRIVATE ${UMBRA_FUZZ_FLAGS})
  target_compile_definitions(${name} PRIVATE
    UMBRA_DEFAULT_SCENARIO="${PROJECT_SOURCE_DIR}/samples/scenarios/umbra_t_junction.xml")
endfunction()
umbra_fuzz_target(fuzz_commonroad fuzz_commonroad.cpp)
# The Lanelet2 map reader (engine/io) and the network, grid and steps after it.
umbra_fuzz_target(fuzz_lanelet2 fuzz_lanelet2.cpp)
# The ego CSV reader (engine/io).
umbra_fuzz_target(fuzz_ego_csv fuzz_ego_csv.cpp)
# The object-list reader (engine/io, --obstacles).
umbra_fuzz_target(fuzz_obstacle_csv fuzz_obstacle_csv.cpp)
umbra_fuzz_target(fuzz_config fuzz_config.cpp)
umbra_fuzz_target(fuzz_engine_step fuzz_engine_step.cpp)
# What umbra writes (CommonRoad export, JSON), read back.
umbra_fuzz_target(fuzz_export fuzz_export.cpp ${PROJECT_SOURCE_DIR}/samples/umbra/report.cpp
                  ${PROJECT_SOURCE_DIR}/samples/umbra/output_file.cpp)
target_include_directories(fuzz_export PRIVATE ${PROJECT_SOURCE_DIR}/samples/umbra)
target_link_libraries(fuzz_export PRIVATE nlohmann_json::nlohmann_json)
# Static occluders: occupancy grids (map_server YAML + PGM) and PCD point clouds.
umbra_fuzz_target(fuzz_pgm fuzz_pgm.cpp)
umbra_fuzz_target(fuzz_pcd fuzz_pcd.cpp)
