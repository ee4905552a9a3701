# flexarm_node: what every service process shares: command line, config loading, signals,
# logging, the ServiceStatus reporter and the CommandLog of a trial's commands (and the
# header-only percentile.hpp, which the DDS-free cores use too).
add_library(flexarm_node STATIC command_log.cpp realtime.cpp service_options.cpp
  status_reporter.cpp)
target_include_directories(flexarm_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(flexarm_node
  PUBLIC flexarm_dds flexarm_common flexarm_protocol CLI11::CLI11 spdlog::spdlog
  PRIVATE flexarm_warnings)
target_compile_definitions(flexarm_node PRIVATE FLEXARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
