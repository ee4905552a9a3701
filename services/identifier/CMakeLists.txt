# flexarm-identifier: the identification trial on the plant service, then the estimate.
# flexarm_identifier_core holds the DDS-free part (the trial's protocol and the reports that
# flexarm-identify and flexarm-run share) so that tests and tools can link it.
flexarm_service(identifier CORE identifier_core.cpp identification_report.cpp
  NODE identifier_node.cpp)
target_link_libraries(flexarm_identifier_core PUBLIC nlohmann_json::nlohmann_json
  PRIVATE yaml-cpp)
