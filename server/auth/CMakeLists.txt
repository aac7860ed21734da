add_library(snowpile_auth STATIC token.cpp)
target_include_directories(snowpile_auth PUBLIC ${PROJECT_SOURCE_DIR})
