# What the CLI prints: tables of jobs and the progress bar.
add_library(snowpile_tables STATIC tables.cpp progress_bar.cpp)
target_include_directories(snowpile_tables PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(snowpile_tables PUBLIC snowpile_service_proto)

add_executable(snowpile main.cpp remote.cpp)
target_link_libraries(snowpile PRIVATE snowpile_jobs snowpile_tables snowpile_service_proto CLI11::CLI11)
install(TARGETS snowpile RUNTIME DESTINATION bin)
