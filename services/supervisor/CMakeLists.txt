add_library(flexarm_supervisor_core STATIC supervisor_core.cpp)
target_include_directories(flexarm_supervisor_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(flexarm_supervisor_core PUBLIC flexarm_common flexarm_idl flexarm_protocol
  PRIVATE flexarm_warnings)

add_executable(flexarm-supervisor main.cpp supervisor_node.cpp)
target_link_libraries(flexarm-supervisor PRIVATE flexarm_supervisor_core flexarm_node
  flexarm_warnings)
