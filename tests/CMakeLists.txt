include(GoogleTest)

# The reference set-up computed with GNU Octave (see data/paper_setup.README.md).
set(FLEXARM_REFERENCE_JSON ${CMAKE_CURRENT_SOURCE_DIR}/data/paper_setup.json)

# flexarm_add_test(NAME name SOURCES ... LIBS ... LABELS ...)
function(flexarm_add_test)
  cmake_parse_arguments(T "" "NAME" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} GTest::gtest_main nlohmann_json::nlohmann_json
    flexarm_warnings)
  target_include_directories(${T_NAME} PRIVATE ${CMAKE_CURRENT_FUNCTION_LIST_DIR})
  target_compile_definitions(${T_NAME} PRIVATE
    FLEXARM_REFERENCE_JSON="${FLEXARM_REFERENCE_JSON}"
    FLEXARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    FLEXARM_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
  set_target_properties(${T_NAME} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  gtest_discover_tests(${T_NAME} DISCOVERY_TIMEOUT 30 PROPERTIES LABELS "${T_LABELS}")
endfunction()

# What the end-to-end tests share (flexarm-run as a child process, the run database).
add_library(flexarm_e2e_support STATIC support/e2e_support.cpp)
target_include_directories(flexarm_e2e_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(flexarm_e2e_support PUBLIC SQLite::SQLite3 nlohmann_json::nlohmann_json
  GTest::gtest PRIVATE flexarm_warnings)
target_compile_definitions(flexarm_e2e_support PRIVATE
  FLEXARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FLEXARM_BIN_DIR="${CMAKE_BINARY_DIR}/bin")

add_subdirectory(common)
add_subdirectory(tools)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/services/CMakeLists.txt)
  add_subdirectory(services)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/integration/CMakeLists.txt)
  add_subdirectory(integration)
endif()
add_subdirectory(fuzz)
# Deployment: compose files, Cyclone DDS interop, two hosts in network namespaces.
add_subdirectory(deploy)
add_subdirectory(interop)
add_subdirectory(multihost)
# The compose deployment on podman (label compose, domains 179-181).
add_subdirectory(compose)
