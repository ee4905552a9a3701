# RecorderCore without DDS, on temporary SQLite files.
flexarm_add_test(NAME recorder_core_tests
  SOURCES recorder_core_test.cpp
  LIBS flexarm_recorder_core
  LABELS unit)
