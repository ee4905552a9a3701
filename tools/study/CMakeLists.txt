add_library(flexarm_study STATIC estimator_study.cpp)
target_include_directories(flexarm_study PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(flexarm_study PUBLIC flexarm_common PRIVATE flexarm_warnings)

add_executable(flexarm-study-estimator main.cpp)
target_link_libraries(flexarm-study-estimator PRIVATE flexarm_tool_cli flexarm_study CLI11::CLI11
  nlohmann_json::nlohmann_json flexarm_warnings)
target_compile_definitions(flexarm-study-estimator PRIVATE
  FLEXARM_DEFAULT_CONFIG="${PROJECT_SOURCE_DIR}/deploy/config/paper.yaml")
