# flexarm-identifier: the identification trial on the plant service, then the estimate.
# flexarm_identifier_core holds the DDS-free part (the trial's protocol and the reports that
# flexarm-identify and flexarm-run share) so that tests and tools can link it.
add_library(flexarm_identifier_core STATIC identifier_core.cpp identification_report.cpp)
target_include_directories(flexarm_identifier_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(flexarm_identifier_core
  PUBLIC flexarm_common flexarm_idl flexarm_protocol nlohmann_json::nlohmann_json
  PRIVATE yaml-cpp flexarm_warnings)

add_executable(flexarm-identifier main.cpp identifier_node.cpp)
target_link_libraries(flexarm-identifier PRIVATE flexarm_identifier_core flexarm_node
  flexarm_warnings)
