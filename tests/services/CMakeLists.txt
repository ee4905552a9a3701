# Tests of services/: the DDS layer (dds/) and the recorder's database (recorder_db/).
# Added from tests/CMakeLists.txt with add_subdirectory(services).
#
# Every test gets, through its environment:
#   FLEXARM_TEST_DOMAIN  a DDS domain id in 100..199 used by no other test executable, so
#                        that tests run in parallel (ctest -j) never discover each other;
#   FLEXARM_PROFILES     the XML profiles file of the source tree.
# Within one executable the tests also use topic names derived from the test name.
# Labels: "dds"  tests of the DDS layer; those that start participants use the loopback
#                profile (127.0.0.1 and shared memory only);
#         "unit" fast tests that start no DDS participant.
include(GoogleTest)

set(flexarm_profiles ${PROJECT_SOURCE_DIR}/deploy/profiles/flexarm.xml)

# flexarm_service_test(<name> DOMAIN <id> LABELS <labels...> SOURCES <files...> LIBS <libs...>)
function(flexarm_service_test name)
  cmake_parse_arguments(arg "" "DOMAIN" "LABELS;SOURCES;LIBS" ${ARGN})
  if(arg_DOMAIN LESS 100 OR arg_DOMAIN GREATER 199)
    message(FATAL_ERROR "${name}: test domain ${arg_DOMAIN} is outside 100..199")
  endif()
  add_executable(${name} ${arg_SOURCES})
  target_link_libraries(${name} PRIVATE ${arg_LIBS} flexarm_warnings)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    FLEXARM_SOURCE_PROFILES="${flexarm_profiles}"
    FLEXARM_DEFAULT_TEST_DOMAIN=${arg_DOMAIN})
  # ENVIRONMENT holds two variables, a list that gtest_discover_tests' PROPERTIES would split;
  # so the discovered tests (TEST_LIST) get their environment and labels from an include file
  # that ctest reads after the discovery file.
  gtest_discover_tests(${name}
    TEST_LIST ${name}_TESTS
    DISCOVERY_TIMEOUT 30
    PROPERTIES TIMEOUT 60)
  set(properties_file ${CMAKE_CURRENT_BINARY_DIR}/${name}_properties.cmake)
  file(WRITE ${properties_file}
    "if(${name}_TESTS)\n"
    "  set_tests_properties(\${${name}_TESTS} PROPERTIES\n"
    "    ENVIRONMENT \"FLEXARM_TEST_DOMAIN=${arg_DOMAIN};FLEXARM_PROFILES=${flexarm_profiles}\"\n"
    "    LABELS \"${arg_LABELS}\")\n"
    "endif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${properties_file})
endfunction()

flexarm_service_test(idl_types_test DOMAIN 101 LABELS dds unit
  SOURCES dds/idl_types_test.cpp
  LIBS flexarm_dds GTest::gtest_main)

# Domains 104 and 105 (its ports are bound briefly to test them).
flexarm_service_test(participant_id_test DOMAIN 104 LABELS dds unit
  SOURCES dds/participant_id_test.cpp
  LIBS flexarm_dds GTest::gtest_main)

# The SYS_gettid cache of Fast DDS's per-sample thread check (services/dds/thread_id_cache.hpp).
flexarm_service_test(thread_id_cache_test DOMAIN 106 LABELS dds unit
  SOURCES dds/thread_id_cache_test.cpp
  LIBS flexarm_dds GTest::gtest_main)

flexarm_service_test(pubsub_test DOMAIN 102 LABELS dds
  SOURCES dds/pubsub_test.cpp
  LIBS flexarm_dds GTest::gtest)

# A participant without shared memory has data-sharing off too (flexarm-run --capture).
flexarm_service_test(udp_only_test DOMAIN 173 LABELS dds
  SOURCES dds/udp_only_test.cpp
  LIBS flexarm_dds GTest::gtest_main)

# DDS Security with the set-up of tools/security/secure_init.sh (openssl). Domains 185-187.
flexarm_service_test(security_test DOMAIN 185 LABELS security
  SOURCES dds/security_test.cpp
  LIBS flexarm_dds GTest::gtest_main)
target_compile_definitions(security_test PRIVATE FLEXARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

flexarm_service_test(run_database_test DOMAIN 103 LABELS unit
  SOURCES recorder_db/run_database_test.cpp
  LIBS flexarm_recorder_db GTest::gtest_main)

# Unit tests of the services' DDS-free cores and libraries, each folder with its own
# CMakeLists.txt.
foreach(core_tests node protocol plant estimator controller learner recorder supervisor
    identifier bridge)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${core_tests}/CMakeLists.txt)
    add_subdirectory(${core_tests})
  endif()
endforeach()
