# flexarm-export-mcap: a run's run.db as MCAP (tools/lab export --mcap). The export itself is
# flexarm_export_mcap (tested in tests/tools/export_mcap).
add_library(flexarm_export_mcap STATIC run_db_export.cpp)
target_include_directories(flexarm_export_mcap PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(flexarm_export_mcap PUBLIC flexarm_mcap_recording flexarm_recorder_db
  flexarm_common flexarm_idl PRIVATE flexarm_warnings)

add_executable(flexarm-export-mcap main.cpp)
target_link_libraries(flexarm-export-mcap PRIVATE flexarm_export_mcap CLI11::CLI11
  nlohmann_json::nlohmann_json flexarm_warnings)
