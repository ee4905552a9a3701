flexarm_add_test(NAME controller_core_tests
  SOURCES controller_core_test.cpp
  LIBS flexarm_controller_core
  LABELS unit)
