add_executable(flexarm-identify main.cpp)
target_link_libraries(flexarm-identify PRIVATE flexarm_tool_cli
  flexarm_identifier_core flexarm_recorder_db
  CLI11::CLI11 flexarm_warnings)
target_compile_definitions(flexarm-identify PRIVATE
  FLEXARM_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/deploy/config/paper.yaml")
