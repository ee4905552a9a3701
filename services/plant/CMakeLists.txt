# flexarm-plant: the rig I/O (PlantDriver; SimulatedPlantDriver over RigSimulator) and the
# trial state machine. flexarm_plant_core holds the DDS-free part so that tests can link it.
flexarm_service(plant
  CORE command_inbox.cpp loop_timing.cpp plant_core.cpp plant_driver.cpp
  NODE plant_node.cpp)
