# flexarm_common: the numerics (model, discretisation, Riccati, LQG, reference, estimators,
# ILC, identification) and the experiment configuration. Plain C++ over Eigen: no DDS, no logging.
# Layers, bottom to top; a folder includes only its own and lower ones
# (tests/common/layering_test.py): model/ (plant model, ZOH, rig simulator), control/ (Riccati,
# LQR/Kalman, LQG and its closed loop, products with its lifted Tu), reference/, estimation/,
# identification/, ilc/, config/ (the YAML loader and the experiment's design from it).
add_library(flexarm_common STATIC
  model/flexible_joint.cpp
  model/discretize.cpp
  model/rig_simulator.cpp
  model/rig_spread.cpp
  control/dare.cpp
  control/lqr.cpp
  control/lqg.cpp
  control/closed_loop.cpp
  control/lower_toeplitz.cpp
  control/spd_inverse.cpp
  reference/s_curve.cpp
  estimation/arm_angle_estimator.cpp
  ilc/lifted_ilc.cpp
  ilc/riccati_ilc.cpp
  ilc/zero_phase_filter.cpp
  ilc/heuristic_ilc.cpp
  ilc/gradient_ilc.cpp
  ilc/model_free_ilc.cpp
  ilc/learning_law.cpp
  ilc/constrained_ilc.cpp
  ilc/frequency_condition.cpp
  ilc/heuristic_design.cpp
  ilc/trial_channel.cpp
  ilc/matrix_free_analysis.cpp
  ilc/trial_metrics.cpp
  config/experiment_config.cpp
  config/experiment_design.cpp
  identification/prbs_signal.cpp
  identification/identification_data.cpp
  identification/grey_box_pem.cpp
  identification/model_validation.cpp
  identification/identify_flexible_joint.cpp
  identification/io_data.cpp
  identification/frequency_response_estimate.cpp
)
target_include_directories(flexarm_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# FFTW (Debian's libfftw3-dev) for the nonparametric frequency response estimate and the
# products with the lifted Tu (control/lower_toeplitz.hpp).
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
target_link_libraries(flexarm_common
  PUBLIC Eigen3::Eigen
  PRIVATE yaml-cpp PkgConfig::FFTW3 flexarm_warnings)
set_target_properties(flexarm_common PROPERTIES POSITION_INDEPENDENT_CODE ON)
