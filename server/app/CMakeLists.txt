add_executable(snowpiled main.cpp)
target_link_libraries(snowpiled PRIVATE snowpile_rpc spdlog::spdlog CLI11::CLI11 grpc++_reflection)
install(TARGETS snowpiled RUNTIME DESTINATION bin)
