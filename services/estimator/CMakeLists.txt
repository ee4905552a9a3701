# flexarm-estimator: live and per-trial arm-angle estimates for one plant.
# flexarm_estimator_core holds the DDS-free logic so that tests can link it.
add_library(flexarm_estimator_core STATIC estimator_core.cpp)
target_include_directories(flexarm_estimator_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(flexarm_estimator_core
  PUBLIC flexarm_common flexarm_idl flexarm_protocol
  PRIVATE flexarm_warnings)

add_executable(flexarm-estimator main.cpp estimator_node.cpp)
target_link_libraries(flexarm-estimator PRIVATE flexarm_estimator_core flexarm_node flexarm_warnings)
