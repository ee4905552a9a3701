# The estimator study's experiment and verdict.
flexarm_add_test(NAME estimator_study_tests
  SOURCES estimator_study_test.cpp
  LIBS flexarm_study
  LABELS unit)
