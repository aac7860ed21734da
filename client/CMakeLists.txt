add_executable(snowpile main.cpp progress_bar.cpp remote.cpp)
target_link_libraries(snowpile PRIVATE snowpile_jobs snowpile_service_proto CLI11::CLI11)
