# The store: the only code that includes <sqlite3.h>.
find_package(SQLite3 REQUIRED)
add_library(snowpile_store STATIC database.cpp job_store.cpp)
target_include_directories(snowpile_store PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(snowpile_store PRIVATE SQLite::SQLite3)
