# The design tool as a user runs it.
flexarm_add_test(NAME design_tool_tests
  SOURCES design_tool_test.cpp
  LIBS Eigen3::Eigen flexarm_e2e_support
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
add_subdirectory(monitor)

# flexarm-bench-loop's statistics and the plant's timing log.
flexarm_add_test(NAME bench_loop_stats_tests
  SOURCES latency_stats_test.cpp
  LIBS flexarm_bench_loop_lib
  LABELS unit)
