flexarm_add_test(NAME estimator_core_tests
  SOURCES estimator_core_test.cpp
  LIBS flexarm_estimator_core
  LABELS unit)
