find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per folder; each test gets its folder's label.
function(snowpile_test_suite name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE snowpile_jobs snowpile_store snowpile_auth GTest::gtest_main)
  # One thread per test: ctest runs two at once on the 2-core CI machine. A test
  # that asks for a team of two shares the cores with the other test, so its
  # threads wait asleep, not spinning: a two-thread pour beside a busy core took
  # 23 s spinning and 10 s asleep (7 s alone). Waiting changes no result.
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} ENVIRONMENT OMP_NUM_THREADS=1
                       ENVIRONMENT_MODIFICATION OMP_WAIT_POLICY=set:PASSIVE
                       DISCOVERY_TIMEOUT 60)
endfunction()

file(GLOB unit_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*_test.cpp)
snowpile_test_suite(unit_tests unit ${unit_sources})
target_link_libraries(unit_tests PRIVATE snowpile_tables)
# The thread team's tests again under ThreadSanitizer: it found a joining thread
# running a past region's body, which no ordinary run had shown
# (docs/performance.md, thirty-eighth round). The team alone, so it builds in seconds.
add_executable(parallel_tsan_tests ${CMAKE_CURRENT_SOURCE_DIR}/unit/parallel_test.cpp
               ${PROJECT_SOURCE_DIR}/server/dem/parallel.cpp)
target_include_directories(parallel_tsan_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_options(parallel_tsan_tests PRIVATE -fsanitize=thread -O1 -g)
target_link_options(parallel_tsan_tests PRIVATE -fsanitize=thread)
target_link_libraries(parallel_tsan_tests PRIVATE GTest::gtest_main)
add_test(NAME Parallel.UnderThreadSanitizer COMMAND parallel_tsan_tests)
set_tests_properties(Parallel.UnderThreadSanitizer PROPERTIES LABELS unit TIMEOUT 120
  ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE;TSAN_OPTIONS=halt_on_error=1:exitcode=66")
file(GLOB validation_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/validation/*_test.cpp)
list(FILTER validation_sources EXCLUDE REGEX "thesis_preset_test")
snowpile_test_suite(validation_tests validation ${validation_sources})
# A scene the benchmarks also run is read from its file in tests/bench, not copied.
target_compile_definitions(validation_tests PRIVATE SNOWPILE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Long physics runs: `ctest --preset slow`.
snowpile_test_suite(slow_tests slow ${CMAKE_CURRENT_SOURCE_DIR}/validation/thesis_preset_test.cpp)

add_subdirectory(e2e)
add_subdirectory(bench)

# The real daemon on a free loopback port, driven by the CLI and by grpcio.
add_test(NAME DaemonCli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/daemon_cli_test.sh
         $<TARGET_FILE:snowpiled> $<TARGET_FILE:snowpile>)
set_tests_properties(DaemonCli PROPERTIES LABELS integration TIMEOUT 300 ENVIRONMENT OMP_NUM_THREADS=1)

# snowpile's local commands: `measure` on a known cone and its options' ranges, `run --output`.
add_test(NAME CliLocal COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/cli_local_test.sh $<TARGET_FILE:snowpile>)
set_tests_properties(CliLocal PROPERTIES LABELS integration TIMEOUT 60)

# The dashboard in Debian's chromium, driven by playwright-core (deploy/setup.sh
# runs `npm ci` in tests/web). Screenshots go to build/tests/web-artifacts/.
find_program(NODE_EXECUTABLE node REQUIRED)
add_test(NAME WebDashboard COMMAND ${NODE_EXECUTABLE} --test ${CMAKE_CURRENT_SOURCE_DIR}/web/dashboard.test.mjs
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/web)
set_tests_properties(WebDashboard PROPERTIES LABELS web TIMEOUT 600
  ENVIRONMENT "OMP_NUM_THREADS=1;SNOWPILE_BUILD_DIR=${PROJECT_BINARY_DIR};SNOWPILE_WEB_ARTIFACTS=${CMAKE_CURRENT_BINARY_DIR}/web-artifacts")

# Reliability (issue 7): kill -9 under load, resume from a checkpoint, load with
# dropping watchers, tokens and TLS on a non-loopback address. Debian's python3
# has grpcio; the stubs are generated into build/python.
set(snowpile_py_env "OMP_NUM_THREADS=1;SNOWPILE_BUILD_DIR=${PROJECT_BINARY_DIR}")
foreach(py crash resume load bad_inputs)
  add_test(NAME Reliability.${py} COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/integration/${py}_test.py)
  set_tests_properties(Reliability.${py} PROPERTIES LABELS integration TIMEOUT 600 ENVIRONMENT "${snowpile_py_env}")
endforeach()
add_test(NAME Reliability.auth COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/auth_test.sh
         $<TARGET_FILE:snowpiled> $<TARGET_FILE:snowpile>)
set_tests_properties(Reliability.auth PROPERTIES LABELS integration TIMEOUT 120 SKIP_RETURN_CODE 77)

# The spec fuzzer (clang + libFuzzer + sanitizers, its own build folder
# build-fuzz), for a bounded number of inputs.
add_test(NAME FuzzSpec COMMAND bash ${PROJECT_SOURCE_DIR}/tests/fuzz/run.sh 20000)
set_tests_properties(FuzzSpec PROPERTIES LABELS fuzz TIMEOUT 900)
# The speed-against-error report's tables and plots (tests/bench/speed_vs_error.py).
add_test(NAME SpeedVsError.TablesAndPlots COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/unit/speed_vs_error_test.py)
set_tests_properties(SpeedVsError.TablesAndPlots PROPERTIES LABELS unit TIMEOUT 60)
# The A/B timing script's rows, summaries and refusals (tests/bench/bench_ab.sh; times not checked).
add_test(NAME BenchAb.SummarisesBuildsInTurn COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/unit/bench_ab_test.sh
         $<TARGET_FILE:dem_bench>)
set_tests_properties(BenchAb.SummarisesBuildsInTurn PROPERTIES LABELS unit TIMEOUT 60)
# The whole thesis run's summary, projection and plot (tests/bench/thesis_run.py).
add_test(NAME ThesisRun.SummaryAndProjection COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/unit/thesis_run_test.py)
set_tests_properties(ThesisRun.SummaryAndProjection PROPERTIES LABELS unit TIMEOUT 60)
add_test(NAME DeployUnits COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/deploy_units_test.sh
         ${PROJECT_SOURCE_DIR} $<TARGET_FILE:snowpiled> $<TARGET_FILE:snowpile-web>)
set_tests_properties(DeployUnits PROPERTIES LABELS unit SKIP_RETURN_CODE 77)
