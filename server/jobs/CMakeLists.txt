include(${PROJECT_SOURCE_DIR}/cmake/EmbedPresets.cmake)
snowpile_embed_presets(${CMAKE_CURRENT_BINARY_DIR}/presets_embedded.cpp)

add_library(snowpile_jobs STATIC
  field_path.cpp
  queue.cpp
  run.cpp
  spec.cpp
  sweep.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/presets_embedded.cpp
)
target_include_directories(snowpile_jobs PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(snowpile_jobs PUBLIC snowpile_dem snowpile_proto snowpile_store spdlog::spdlog)
