# The trial protocol (services/protocol, no DDS): the record checks and TrialFollower.
# Domains 110 to 114 (no participant is started; every executable has its own id).
flexarm_service_test(record_checks_test DOMAIN 110 LABELS unit
  SOURCES record_checks_test.cpp
  LIBS flexarm_protocol GTest::gtest_main)

flexarm_service_test(trial_follower_test DOMAIN 111 LABELS unit
  SOURCES trial_follower_test.cpp
  LIBS flexarm_protocol GTest::gtest_main)

flexarm_service_test(trial_control_test DOMAIN 112 LABELS unit
  SOURCES trial_control_test.cpp
  LIBS flexarm_protocol GTest::gtest_main)

flexarm_service_test(plant_ids_test DOMAIN 113 LABELS unit
  SOURCES plant_ids_test.cpp
  LIBS flexarm_protocol GTest::gtest_main)

flexarm_service_test(plant_ownership_test DOMAIN 114 LABELS unit
  SOURCES plant_ownership_test.cpp
  LIBS flexarm_protocol GTest::gtest_main)
