# samples/: the programs users run.
# umbra: the command-line program (build/umbra), one file per command plus
# its options, reports and frames (pictures with Cairo, render.cpp).
add_library(umbra_render STATIC umbra/render.cpp umbra/output_file.cpp)
target_include_directories(umbra_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/umbra)
target_link_libraries(umbra_render PUBLIC umbra_core PRIVATE umbra_options PkgConfig::CAIRO)
# The exports (CommonRoad, GeoJSON, solutions) and the JSON/CSV helpers,
# shared by the program and the tests.
add_library(umbra_exports STATIC umbra/exports.cpp umbra/report.cpp)
target_link_libraries(umbra_exports PUBLIC umbra_core umbra_io umbra_polygon umbra_render umbra_report
                      nlohmann_json::nlohmann_json
                      PRIVATE umbra_options)
add_executable(umbra umbra/main.cpp umbra/options.cpp umbra/models.cpp umbra/frames.cpp
               umbra/inputs.cpp umbra/cmd_validate.cpp umbra/cmd_run.cpp umbra/cmd_compare.cpp umbra/cmd_drive.cpp
               umbra/cmd_evaluate.cpp)
target_link_libraries(umbra PRIVATE umbra_core umbra_io umbra_polygon umbra_render umbra_exports umbra_options CLI11::CLI11
                      nlohmann_json::nlohmann_json)
target_compile_definitions(umbra PRIVATE UMBRA_VERSION="${PROJECT_VERSION}"
  UMBRA_DEFAULT_SCENARIO="${CMAKE_CURRENT_SOURCE_DIR}/scenarios/umbra_t_junction.xml"
  UMBRA_SHARED_DIR="${UMBRA_SHARED_DIR}")
# The executable lives at build/umbra, as the README says.
set_target_properties(umbra PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
# umbra report (and run's and drive's --report, --video): the HTML page, its
# script and style (umbra/report_page/) embedded as strings, and the video
# (Debian's ffmpeg as a child process).
include(${PROJECT_SOURCE_DIR}/cmake/UmbraEmbedText.cmake)
umbra_embed_text(${CMAKE_CURRENT_BINARY_DIR}/generated/report_page_assets.hpp
  kReportCss umbra/report_page/report.css kReportJs umbra/report_page/report.js
  kErrorHookJs umbra/report_page/error_hook.js)
add_library(umbra_report STATIC umbra/html_report.cpp umbra/video.cpp)
target_include_directories(umbra_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/umbra
                           PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(umbra_report PUBLIC umbra_core nlohmann_json::nlohmann_json PRIVATE umbra_render umbra_options)
target_sources(umbra PRIVATE umbra/cmd_report.cpp)
target_link_libraries(umbra PRIVATE umbra_report)
# The embedding examples: a fixed-rate loop with obstacles fed from outside.
add_subdirectory(embed)
