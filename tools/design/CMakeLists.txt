add_executable(flexarm-design main.cpp)
target_link_libraries(flexarm-design PRIVATE flexarm_tool_cli
  flexarm_common CLI11::CLI11 nlohmann_json::nlohmann_json
  flexarm_warnings)
target_compile_definitions(flexarm-design PRIVATE
  FLEXARM_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/deploy/config/paper.yaml")
