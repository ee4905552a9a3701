# flexarm-controller: LQG feedback + ILC feed-forward for one plant.
# flexarm_controller_core holds the DDS-free logic so that tests can link it.
add_library(flexarm_controller_core STATIC controller_core.cpp)
target_include_directories(flexarm_controller_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(flexarm_controller_core
  PUBLIC flexarm_common flexarm_idl flexarm_protocol
  PRIVATE flexarm_warnings)

add_executable(flexarm-controller main.cpp controller_node.cpp)
target_link_libraries(flexarm-controller PRIVATE flexarm_controller_core flexarm_node flexarm_warnings)
