add_library(snowpile_web STATIC gateway.cpp)
target_include_directories(snowpile_web PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(snowpile_web PUBLIC snowpile_service_proto snowpile_tables snowpile_auth PkgConfig::HTTPLIB
                      PkgConfig::GRPCPP spdlog::spdlog)

add_executable(snowpile-web main.cpp)
target_compile_definitions(snowpile-web PRIVATE SNOWPILE_WEB_STATIC_DIR="${CMAKE_CURRENT_SOURCE_DIR}/static")
target_link_libraries(snowpile-web PRIVATE snowpile_web CLI11::CLI11)
install(TARGETS snowpile-web RUNTIME DESTINATION bin)
install(DIRECTORY static/ DESTINATION share/snowpile/web)
