# flexarm-plant: the rig I/O (PlantDriver; SimulatedPlantDriver over RigSimulator) and the
# trial state machine. flexarm_plant_core holds the DDS-free part so that tests can link it.
add_library(flexarm_plant_core STATIC command_inbox.cpp loop_timing.cpp plant_core.cpp
  plant_driver.cpp)
target_include_directories(flexarm_plant_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(flexarm_plant_core
  PUBLIC flexarm_common flexarm_idl flexarm_protocol
  PRIVATE flexarm_warnings)

add_executable(flexarm-plant main.cpp plant_node.cpp)
target_link_libraries(flexarm-plant PRIVATE flexarm_plant_core flexarm_node flexarm_warnings)
