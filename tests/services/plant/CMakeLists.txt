# PlantCore, SimulatedPlantDriver and RigIoMapping without DDS.
flexarm_add_test(NAME plant_core_tests
  SOURCES plant_core_test.cpp
  LIBS flexarm_plant_core
  LABELS unit)
