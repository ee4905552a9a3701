flexarm_add_test(NAME common_tests
  SOURCES
    model/flexible_joint_test.cpp
    model/discretize_test.cpp
    model/closed_loop_test.cpp
    model/rig_simulator_test.cpp
    control/dare_test.cpp
    control/lqg_test.cpp
    reference/s_curve_test.cpp
    estimation/arm_angle_estimator_test.cpp
    ilc/lifted_ilc_test.cpp
    ilc/trial_metrics_test.cpp
    config/experiment_config_test.cpp
  LIBS flexarm_common
  LABELS unit)

