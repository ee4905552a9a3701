# End-to-end: the real binaries, started by flexarm-run on an isolated domain, judged on what
# the recorder stored. Each test has its own DDS domain id.
flexarm_add_test(NAME experiment_e2e_tests
  SOURCES experiment_e2e_test.cpp
  LIBS SQLite::SQLite3 flexarm_common
  LABELS e2e)
add_dependencies(experiment_e2e_tests flexarm-run flexarm-plant flexarm-controller
  flexarm-estimator flexarm-learner flexarm-recorder flexarm-supervisor)
