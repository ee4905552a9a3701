# The identification numerics (common/identification/): PRBS, grey-box PEM, validation, CSV.
flexarm_add_test(NAME identification_tests
  SOURCES
    prbs_signal_test.cpp
    identification_data_test.cpp
    grey_box_pem_test.cpp
    model_validation_test.cpp
    identify_flexible_joint_test.cpp
    io_data_test.cpp
    frequency_response_estimate_test.cpp
  LIBS flexarm_common
  LABELS unit)
