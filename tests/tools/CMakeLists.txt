# The design tool as a user runs it.
flexarm_add_test(NAME design_tool_tests
  SOURCES design_tool_test.cpp
  LIBS flexarm_common flexarm_e2e_support
  LABELS unit)
add_dependencies(design_tool_tests flexarm-design)

# The identification tool as a user runs it (tools/lab identify).
flexarm_add_test(NAME identify_tool_tests
  SOURCES identify_tool_test.cpp
  LIBS flexarm_common flexarm_e2e_support
  LABELS unit)
add_dependencies(identify_tool_tests flexarm-identify)

add_subdirectory(report)
add_subdirectory(study)
add_subdirectory(compare_laws)
add_subdirectory(monitor)
add_subdirectory(export_mcap)

# flexarm-bench-loop's statistics and the plant's timing log.
flexarm_add_test(NAME bench_loop_stats_tests
  SOURCES latency_stats_test.cpp
  LIBS flexarm_bench_loop_lib
  LABELS unit)

# tools/lab's documents on stdout (--json, export --csv) hold nothing else: the commands run
# through tools/lab on this build folder (FLEXARM_BUILD_DIR), a short run on DDS domain 171,
# the monitor on the empty domain 172.
add_test(NAME lab_stdout
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/lab_stdout_test.py)
set_tests_properties(lab_stdout PROPERTIES
  LABELS e2e
  TIMEOUT 600
  ENVIRONMENT "FLEXARM_SOURCE_DIR=${PROJECT_SOURCE_DIR};FLEXARM_BUILD_DIR=${CMAKE_BINARY_DIR};FLEXARM_TEST_DOMAIN=171;FLEXARM_MONITOR_DOMAIN=172;FLEXARM_BENCHMARKS=$<BOOL:${FLEXARM_BUILD_BENCHMARKS}>")

# tools/lab shm-clean: the data-sharing segments of killed processes go, live and new ones stay.
add_test(NAME lab_shm_clean
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/lab_shm_clean_test.py)
set_tests_properties(lab_shm_clean PROPERTIES
  LABELS unit
  TIMEOUT 120
  ENVIRONMENT "FLEXARM_SOURCE_DIR=${PROJECT_SOURCE_DIR};FLEXARM_BUILD_DIR=${CMAKE_BINARY_DIR}")

# tools/lab bench-lab's script on this build: one rig, one learning trial, simple discovery and
# the discovery server, on DDS domain 226 (127.0.0.1 only).
add_test(NAME bench_lab
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/bench_lab_test.py)
set_tests_properties(bench_lab PROPERTIES
  LABELS e2e
  TIMEOUT 600
  ENVIRONMENT "FLEXARM_SOURCE_DIR=${PROJECT_SOURCE_DIR};FLEXARM_BUILD_DIR=${CMAKE_BINARY_DIR};FLEXARM_TEST_DOMAIN=226")

# flexarm-run's parts: process exits and stopping, the last error line of a service's log,
# --service-args, the relay of the supervisor's log to stdout, the ports a capture filters.
flexarm_add_test(NAME run_launcher_tests
  SOURCES run/process_group_test.cpp run/service_failure_test.cpp run/log_relay_test.cpp
    run/packet_capture_test.cpp
  LIBS flexarm_run_lib
  LABELS unit)

# The bridge page's CDR decoder (services/bridge/web/cdr.js, under Node) against Fast DDS's
# serializer, type by type (tools/npm/cdr_check.mjs).
flexarm_add_test(NAME page_cdr_tests
  SOURCES page/page_cdr_test.cpp
  LIBS flexarm_dds flexarm_e2e_support
  LABELS unit)
target_compile_definitions(page_cdr_tests PRIVATE FLEXARM_NPM_DIR="${FLEXARM_NPM_DIR}")
