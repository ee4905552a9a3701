# flexarm_recorder_db: the run database (SQLite, no DDS). run_database.hpp documents the schema.
add_library(flexarm_recorder_db STATIC
  run_database.cpp run_rows.cpp run_schema.cpp sqlite_statement.cpp)
target_include_directories(flexarm_recorder_db PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(flexarm_recorder_db PUBLIC SQLite::SQLite3 PRIVATE flexarm_warnings)
target_compile_features(flexarm_recorder_db PUBLIC cxx_std_17)
