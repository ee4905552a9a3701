# flexarm_tool_cli: what the command-line tools share (tools/cli, header-only).
add_library(flexarm_tool_cli INTERFACE)
target_include_directories(flexarm_tool_cli INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(flexarm_tool_cli INTERFACE flexarm_common)

add_subdirectory(design)
add_subdirectory(run)
add_subdirectory(identify)
add_subdirectory(inject)
add_subdirectory(bench_loop)
add_subdirectory(study)
add_subdirectory(compare_laws)
add_subdirectory(monitor)
if(FLEXARM_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# flexarm_lab: what `tools/lab run` builds: every service it starts, flexarm-run and
# flexarm-design (the report's design data). No test is in it; `tools/lab build` and
# `tools/lab test` build everything, in the same build folder.
add_custom_target(flexarm_lab)
add_dependencies(flexarm_lab
  flexarm-plant flexarm-estimator flexarm-controller flexarm-learner flexarm-recorder
  flexarm-supervisor flexarm-identifier flexarm-run flexarm-design)
