flexarm_add_test(NAME common_tests
  SOURCES
    model/flexible_joint_test.cpp
    model/discretize_test.cpp
    model/rig_simulator_test.cpp
    model/rig_spread_test.cpp
    control/dare_test.cpp
    control/lqg_test.cpp
    control/closed_loop_test.cpp
    control/lower_toeplitz_test.cpp
    control/spd_inverse_test.cpp
    reference/s_curve_test.cpp
    estimation/arm_angle_estimator_test.cpp
    ilc/lifted_ilc_test.cpp
    ilc/riccati_ilc_test.cpp
    ilc/zero_phase_filter_test.cpp
    ilc/heuristic_ilc_test.cpp
    ilc/gradient_ilc_test.cpp
    ilc/constrained_ilc_test.cpp
    ilc/model_free_ilc_test.cpp
    ilc/frequency_condition_test.cpp
    ilc/heuristic_design_test.cpp
    ilc/trial_channel_test.cpp
    ilc/matrix_free_analysis_test.cpp
    ilc/trial_metrics_test.cpp
    config/experiment_config_test.cpp
    config/experiment_design_test.cpp
  LIBS flexarm_common
  LABELS unit)

# The layers of common/: no file includes a layer above its own (model < control < reference
# < estimation < identification < ilc < config).
add_test(NAME common_layering
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/layering_test.py
    ${PROJECT_SOURCE_DIR}/common)
set_tests_properties(common_layering PROPERTIES LABELS unit)


# Sample times from 16 ms down to 1e-4 s: config limits, LQG and ILC redesign, the rig.
flexarm_add_test(NAME sample_time_range_tests
  SOURCES control/sample_time_range_test.cpp
  LIBS flexarm_common
  LABELS unit)

# docs/configuration.md documents exactly the keys the config loader accepts.
flexarm_add_test(NAME configuration_reference_tests
  SOURCES config/configuration_reference_test.cpp
  LIBS flexarm_common yaml-cpp
  LABELS unit)

add_subdirectory(identification)
