# flexarm-monitor: its state and views (unit), and the binary on a running experiment (e2e).
flexarm_add_test(NAME monitor_state_tests
  SOURCES monitor_state_test.cpp
  LIBS flexarm_monitor_lib
  LABELS unit)

flexarm_add_test(NAME monitor_e2e_tests
  SOURCES monitor_e2e_test.cpp
  LIBS flexarm_run_lib
  LABELS e2e)
add_dependencies(monitor_e2e_tests flexarm-monitor flexarm-plant flexarm-controller
  flexarm-estimator flexarm-learner flexarm-recorder flexarm-supervisor)
