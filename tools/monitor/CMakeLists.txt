# flexarm-monitor: the live view of a running experiment (tools/lab monitor).
# monitor_state is DDS-free (unit-tested); main.cpp wires it to the topics and to discovery.
add_library(flexarm_monitor_lib STATIC monitor_state.cpp)
target_include_directories(flexarm_monitor_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(flexarm_monitor_lib PUBLIC flexarm_common nlohmann_json::nlohmann_json
  PRIVATE flexarm_warnings)

add_executable(flexarm-monitor main.cpp)
target_link_libraries(flexarm-monitor PRIVATE flexarm_tool_cli
  flexarm_monitor_lib flexarm_dds flexarm_common
  CLI11::CLI11 flexarm_warnings)
target_compile_definitions(flexarm-monitor PRIVATE FLEXARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
