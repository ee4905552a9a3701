add_library(flexarm_run_lib STATIC process_group.cpp run_summary.cpp service_failure.cpp
  packet_capture.cpp
  log_relay.cpp)
target_include_directories(flexarm_run_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(flexarm_run_lib PUBLIC nlohmann_json::nlohmann_json SQLite::SQLite3
  Threads::Threads PRIVATE flexarm_warnings)

add_executable(flexarm-run main.cpp)
target_link_libraries(flexarm-run PRIVATE flexarm_tool_cli
  flexarm_run_lib flexarm_common flexarm_identifier_core
  CLI11::CLI11 flexarm_warnings)
