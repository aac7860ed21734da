add_library(snowpile_rpc STATIC service.cpp)
target_include_directories(snowpile_rpc PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(snowpile_rpc PUBLIC snowpile_jobs snowpile_service_proto)
