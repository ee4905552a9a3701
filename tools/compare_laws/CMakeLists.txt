add_library(flexarm_compare_laws STATIC law_comparison.cpp)
target_include_directories(flexarm_compare_laws PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(flexarm_compare_laws PUBLIC flexarm_common flexarm_study
  PRIVATE flexarm_warnings)

add_executable(flexarm-compare-laws main.cpp)
target_link_libraries(flexarm-compare-laws PRIVATE flexarm_tool_cli flexarm_compare_laws
  CLI11::CLI11 nlohmann_json::nlohmann_json flexarm_warnings)
target_compile_definitions(flexarm-compare-laws PRIVATE
  FLEXARM_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/deploy/config/paper.yaml")
