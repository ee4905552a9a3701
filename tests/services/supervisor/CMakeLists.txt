flexarm_add_test(NAME supervisor_core_tests
  SOURCES supervisor_core_test.cpp
  LIBS flexarm_supervisor_core
  LABELS unit)
