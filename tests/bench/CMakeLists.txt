find_package(benchmark REQUIRED)
add_executable(dem_bench dem_bench.cpp)
target_link_libraries(dem_bench PRIVATE snowpile_jobs benchmark::benchmark)
# ctest -L bench runs it (not part of the default preset).
add_test(NAME DemBench COMMAND dem_bench --benchmark_counters_tabular=true)
set_tests_properties(DemBench PROPERTIES LABELS bench TIMEOUT 3600)
