# flexarm_common: the numerics (model, discretisation, Riccati, LQG, reference, estimators,
# ILC) and the experiment configuration. Plain C++ over Eigen: no DDS, no logging.
add_library(flexarm_common STATIC
  model/flexible_joint.cpp
  model/discretize.cpp
  model/closed_loop.cpp
  model/rig_simulator.cpp
  control/dare.cpp
  control/lqr.cpp
  control/lqg.cpp
  reference/s_curve.cpp
  estimation/arm_angle_estimator.cpp
  ilc/lifted_ilc.cpp
  ilc/experiment_design.cpp
  ilc/trial_metrics.cpp
  config/experiment_config.cpp
)
target_include_directories(flexarm_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(flexarm_common
  PUBLIC Eigen3::Eigen
  PRIVATE yaml-cpp flexarm_warnings)
set_target_properties(flexarm_common PROPERTIES POSITION_INDEPENDENT_CODE ON)
