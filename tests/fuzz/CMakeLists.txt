# Built by the `fuzz` preset (clang, libFuzzer, ASan + UBSan): tests/fuzz/run.sh.
add_executable(spec_fuzz spec_fuzz.cpp)
target_link_libraries(spec_fuzz PRIVATE snowpile_jobs)
target_link_options(spec_fuzz PRIVATE -fsanitize=fuzzer)
