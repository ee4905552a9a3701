# PlantCore, SimulatedPlantDriver and RigIoMapping without DDS.
flexarm_add_test(NAME plant_core_tests
  SOURCES plant_core_test.cpp
  LIBS flexarm_plant_core
  LABELS unit)

# The realtime loop's schedule and statistics with a fake clock, and the listener-to-loop inbox.
flexarm_add_test(NAME plant_loop_timing_tests
  SOURCES loop_timing_test.cpp command_inbox_test.cpp
  LIBS flexarm_plant_core
  LABELS unit)

# The realtime per-sample path without allocation (its own executable: it replaces operator new).
flexarm_add_test(NAME plant_loop_path_tests
  SOURCES loop_path_allocation_test.cpp
  LIBS flexarm_plant_core
  LABELS unit)
