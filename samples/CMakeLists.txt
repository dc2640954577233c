# samples/: the programs users run.
add_executable(umbra umbra/main.cpp umbra/cmd_validate.cpp umbra/cmd_run.cpp umbra/run_io.cpp umbra/variant.cpp umbra/cmd_compare.cpp umbra/safety_view.cpp umbra/cmd_drive.cpp)
target_link_libraries(umbra PRIVATE umbra_engine umbra_options)
# The closed loop (planner + occlusion module), shared with the tests.
add_library(umbra_drive STATIC umbra/drive.cpp)
target_include_directories(umbra_drive PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/umbra)
target_link_libraries(umbra_drive PUBLIC umbra_engine PRIVATE umbra_options)
target_link_libraries(umbra PRIVATE umbra_drive)
target_compile_definitions(umbra PRIVATE UMBRA_VERSION="${PROJECT_VERSION}" UMBRA_HAVE_RUN
  UMBRA_DEFAULT_SCENARIO="${CMAKE_CURRENT_SOURCE_DIR}/scenarios/umbra_t_junction.xml"
  UMBRA_SHARED_DIR="${UMBRA_SHARED_DIR}")
# The executable lives at build/umbra, as the README says.
set_target_properties(umbra PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
# Pictures of what the engine saw (Cairo).
add_library(umbra_render STATIC umbra/render.cpp)
target_include_directories(umbra_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(umbra_render PUBLIC umbra_engine PRIVATE umbra_options PkgConfig::CAIRO)
target_link_libraries(umbra PRIVATE umbra_render)
target_compile_definitions(umbra PRIVATE UMBRA_HAVE_RENDER)
# The embedding example: a fixed-rate loop with obstacles fed from outside.
add_subdirectory(embed)
