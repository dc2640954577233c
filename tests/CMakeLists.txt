# tests/: mirrors what it checks. Real scenarios come from UMBRA_SHARED_DIR.
include(GoogleTest)
add_executable(umbra_tests
  test_main.cpp
  test_reader.cpp
  test_bad_input.cpp
  test_frames.cpp
  test_render.cpp
  test_grid_engine.cpp
)
target_link_libraries(umbra_tests PRIVATE umbra_engine umbra_options GTest::gtest pugixml::pugixml umbra_render PkgConfig::CAIRO GEOS::geos_c umbra_octomap)
target_compile_definitions(umbra_tests PRIVATE
  UMBRA_SHARED_DIR="${UMBRA_SHARED_DIR}"
  UMBRA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  UMBRA_BINARY="$<TARGET_FILE:umbra>")
# Sanitizer builds: fontconfig's process-long cache is not a leak of ours.
set(UMBRA_TEST_ENV "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
gtest_discover_tests(umbra_tests DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "${UMBRA_TEST_ENV}")
add_test(NAME cli_smoke COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_smoke.sh $<TARGET_FILE:umbra>
         ${PROJECT_SOURCE_DIR} ${UMBRA_SHARED_DIR})
set_tests_properties(cli_smoke PROPERTIES ENVIRONMENT "${UMBRA_TEST_ENV}")
