add_executable(snowpile main.cpp progress_bar.cpp)
target_link_libraries(snowpile PRIVATE snowpile_jobs CLI11::CLI11)
