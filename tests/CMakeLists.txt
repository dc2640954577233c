# tests/: mirrors what it checks. Real scenarios come from UMBRA_SHARED_DIR.
include(GoogleTest)
add_executable(umbra_tests
  test_main.cpp
  alloc_count.cpp
  test_reader.cpp
  test_obstacle_csv.cpp
  test_geometry.cpp
  test_lanelet2.cpp
  test_exports.cpp
  test_bad_input.cpp
  test_frames.cpp
  test_render.cpp
  test_grid_occlusion.cpp
  test_grid_reach.cpp
  test_polygon_occlusion.cpp
  test_config.cpp
  test_risk.cpp
  test_safety.cpp
  test_drive.cpp
  test_drive_outcomes.cpp
  test_faults.cpp
  test_embed.cpp
  test_obstacle_box.cpp
  test_replay.cpp
  test_kernel_bitgrid.cpp
  test_kernel_visibility.cpp
  test_kernel_reach.cpp
  test_kernel_chamfer.cpp
  test_html_report.cpp
  test_sensors.cpp
  test_static_occluders.cpp
)
target_include_directories(umbra_tests PRIVATE ${PROJECT_SOURCE_DIR}/samples/umbra)
target_link_libraries(umbra_tests PRIVATE umbra_report)  # test_html_report.cpp
target_link_libraries(umbra_tests PRIVATE umbra_core umbra_io umbra_polygon umbra_render umbra_exports umbra_options
                      GTest::gtest
                      pugixml::pugixml PkgConfig::CAIRO GEOS::geos_c umbra_octomap)
target_compile_definitions(umbra_tests PRIVATE
  UMBRA_SHARED_DIR="${UMBRA_SHARED_DIR}"
  UMBRA_SHARED_REQUIRED=$<BOOL:${UMBRA_REQUIRE_SHARED_DATA}>
  UMBRA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  UMBRA_BINARY="$<TARGET_FILE:umbra>")
# Sanitizer builds: fontconfig's process-long cache is not a leak of ours.
set(UMBRA_TEST_ENV "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
# ThreadSanitizer builds: TBB's internals (see tsan.supp), and no reports of
# a plain access against an atomic one (TBB's uninstrumented workers write
# atomically into wait objects on the caller's stack, which later calls
# reuse; docs/reliability.md); any other report fails the test. (One
# variable only: gtest_discover_tests keeps one.)
if(UMBRA_SANITIZE STREQUAL "thread")
  set(UMBRA_TEST_ENV
      "TSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/tsan.supp:report_atomic_races=0:halt_on_error=1:exitcode=66")
endif()
gtest_discover_tests(umbra_tests DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "${UMBRA_TEST_ENV}")
add_test(NAME cli_smoke COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_smoke.sh $<TARGET_FILE:umbra>
         ${PROJECT_SOURCE_DIR} ${UMBRA_SHARED_DIR} $<BOOL:${UMBRA_REQUIRE_SHARED_DATA}>)
set_tests_properties(cli_smoke PROPERTIES ENVIRONMENT "${UMBRA_TEST_ENV}")
# umbra evaluate on a few shared scenarios: --jobs 1 and 2 alike, a bad file refused.
add_test(NAME cli_evaluate COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_evaluate.sh $<TARGET_FILE:umbra>
         ${UMBRA_SHARED_DIR})
set_tests_properties(cli_evaluate PROPERTIES SKIP_RETURN_CODE 77 ENVIRONMENT "${UMBRA_TEST_ENV}")
# umbra evaluate and drive under faults: bad files in a set, an unusable --out,
# a full disk (file size limit), drive's steps.csv across thread counts.
add_test(NAME cli_evaluate_faults COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_evaluate_faults.sh $<TARGET_FILE:umbra>
         ${UMBRA_SHARED_DIR})
set_tests_properties(cli_evaluate_faults PROPERTIES SKIP_RETURN_CODE 77 ENVIRONMENT "${UMBRA_TEST_ENV}")
# Fault tests of the program: exit codes and messages for unusable input.
add_test(NAME cli_faults COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_faults.sh $<TARGET_FILE:umbra>
         ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_faults PROPERTIES ENVIRONMENT "${UMBRA_TEST_ENV}")
# umbra report: bad input (exit codes, messages); the page in headless
# Chromium (console, slider, keys, clicks, screenshots, escaping); the video
# with ffmpeg. The last two skip (77) without their tool unless
# UMBRA_REQUIRE_REPORT_TOOLS is ON (CI).
foreach(mode input page video)
  add_test(NAME cli_report_${mode} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_report.sh $<TARGET_FILE:umbra>
           ${PROJECT_SOURCE_DIR} ${mode} $<BOOL:${UMBRA_REQUIRE_REPORT_TOOLS}>)
  set_tests_properties(cli_report_${mode} PROPERTIES SKIP_RETURN_CODE 77 ENVIRONMENT "${UMBRA_TEST_ENV}")
endforeach()
# Soak (docs/reliability.md): the full engine run is 100,000 steps by hand;
# ctest runs 5,000 steps of the same scenario, which skips (77) without the
# shared folder (fails with UMBRA_REQUIRE_SHARED_DATA). The closed loop's
# soak writes its own road: 10,000 planning cycles, 1,000 under the
# sanitizers (whose slowdown would make the full run take most of CI's time).
add_executable(umbra_soak soak.cpp alloc_count.cpp)
target_link_libraries(umbra_soak PRIVATE umbra_core umbra_io umbra_options)
target_compile_definitions(umbra_soak PRIVATE UMBRA_SHARED_REQUIRED=$<BOOL:${UMBRA_REQUIRE_SHARED_DATA}>)
add_test(NAME soak_5000 COMMAND umbra_soak
         ${UMBRA_SHARED_DIR}/scenarios/extra/ZAM_Tjunction-1_97_P-48837.xml 5000)
set_tests_properties(soak_5000 PROPERTIES SKIP_RETURN_CODE 77 ENVIRONMENT "${UMBRA_TEST_ENV}")
# Under the sanitizers on one thread: there one run in three with two
# threads counted one allocation (timing-dependent, inside TBB's scheduling
# as far as known; docs/reliability.md).
if(UMBRA_SANITIZE)
  set(_umbra_soak_cycles 1000)
  set(_umbra_soak_threads 1)
else()
  set(_umbra_soak_cycles 10000)
  set(_umbra_soak_threads 0)
endif()
add_test(NAME soak_drive_${_umbra_soak_cycles} COMMAND umbra_soak --drive ${_umbra_soak_cycles} --threads
         ${_umbra_soak_threads})
set_tests_properties(soak_drive_${_umbra_soak_cycles} PROPERTIES ENVIRONMENT "${UMBRA_TEST_ENV}")
# Embedding (docs/api.md): the example loop runs and allocates nothing after
# its first tick; the installed package builds it from a separate tree
# (not in sanitizer or fuzz builds: the installed libraries' users would need
# the same instrumentation).
add_test(NAME embed_loop COMMAND embed_loop --steps 40 --require-no-alloc)
set_tests_properties(embed_loop PROPERTIES ENVIRONMENT "${UMBRA_TEST_ENV}")
if(NOT UMBRA_SANITIZE AND NOT UMBRA_FUZZ)
  add_test(NAME install_package COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_package.sh ${PROJECT_BINARY_DIR}
           ${PROJECT_SOURCE_DIR} ${CMAKE_GENERATOR} ${CMAKE_CXX_COMPILER})
endif()
# The Python package's tests (tests/python), with Debian's python3 (NumPy,
# pytest), on the package the build arranges in build/python/umbra.
if(UMBRA_BUILD_PYTHON)
  add_test(NAME python_tests COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
           ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python_tests PROPERTIES ENVIRONMENT
    "PYTHONPATH=${PROJECT_BINARY_DIR}/python;UMBRA_SOURCE_DIR=${PROJECT_SOURCE_DIR};UMBRA_BINARY=$<TARGET_FILE:umbra>;UMBRA_SHARED_DIR=${UMBRA_SHARED_DIR};MPLBACKEND=Agg")
  # pip install . into a venv and python3 -m build, from a copy of the source
  # tree (minutes: two builds of the libraries); skips (77) without python3-venv.
  add_test(NAME python_package_install COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/python_package_install.sh
           ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/python-package-test ${Python_EXECUTABLE})
  set_tests_properties(python_package_install PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 3600)
endif()
# Code checks (docs/design.md, "Code"): every function within its length
# limit (pmccabe), every source formatted (.clang-format).
add_test(NAME function_length COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_function_length.sh ${PROJECT_SOURCE_DIR})
add_test(NAME format COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_format.sh ${PROJECT_SOURCE_DIR})
# The inputs besides the scenario file: object lists, --ego-obstacle, --start/--goal.
add_test(NAME cli_inputs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_inputs.sh $<TARGET_FILE:umbra>
         ${PROJECT_SOURCE_DIR} ${UMBRA_SHARED_DIR} $<BOOL:${UMBRA_REQUIRE_SHARED_DATA}>)
set_tests_properties(cli_inputs PROPERTIES ENVIRONMENT "${UMBRA_TEST_ENV}")
