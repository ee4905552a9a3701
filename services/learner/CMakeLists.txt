# flexarm-learner: the ILC update (protocol step 7). The logic is the DDS-free
# flexarm_learner_core (tested in tests/services/learner); the process wires it to DDS.
add_library(flexarm_learner_core STATIC learner_core.cpp learner_state_store.cpp)
target_include_directories(flexarm_learner_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(flexarm_learner_core PUBLIC flexarm_common flexarm_idl flexarm_protocol
  PRIVATE flexarm_warnings)

add_executable(flexarm-learner main.cpp learner_node.cpp)
target_link_libraries(flexarm-learner PRIVATE flexarm_learner_core flexarm_node flexarm_warnings)
