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
add_subdirectory(export_mcap)
if(FLEXARM_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# flexarm_lab: what `tools/lab run` builds: every service it starts, flexarm-run and
# flexarm-design (the report's design data). No test is in it; `tools/lab build` and
# `tools/lab test` build everything, in the same build folder.
add_custom_target(flexarm_lab)
add_dependencies(flexarm_lab
  flexarm-plant flexarm-estimator flexarm-controller flexarm-learner flexarm-recorder
  flexarm-supervisor flexarm-identifier flexarm-bridge flexarm-run flexarm-design)

# The npm scripts (tools/npm/*.mjs) go beside the packages `tools/lab deps` installs into
# BUILD_DIR/npm (npm ci of tools/npm/package-lock.json), so that node resolves node_modules from
# the script's own folder. Tests find them through FLEXARM_NPM_DIR (set in the top-level
# CMakeLists.txt).
file(GLOB flexarm_npm_scripts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/npm/*.mjs)
foreach(script IN LISTS flexarm_npm_scripts)
  get_filename_component(name ${script} NAME)
  configure_file(${script} ${FLEXARM_NPM_DIR}/${name} COPYONLY)
endforeach()
