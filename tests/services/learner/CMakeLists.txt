# LearnerCore without DDS.
flexarm_add_test(NAME learner_core_tests
  SOURCES learner_core_test.cpp
  LIBS flexarm_learner_core
  LABELS unit)

# flexarm-learner as a process serving many plants, on its own domains 150 and 152.
flexarm_service_test(learner_node_test DOMAIN 150 LABELS dds
  SOURCES learner_node_test.cpp
  LIBS flexarm_learner_core flexarm_dds GTest::gtest_main)
target_include_directories(learner_node_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../dds)
target_compile_definitions(learner_node_test PRIVATE
  FLEXARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" FLEXARM_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(learner_node_test flexarm-learner)

# The learner's persisted state (restart resumes from it).
flexarm_add_test(NAME learner_state_store_tests
  SOURCES learner_state_store_test.cpp
  LIBS flexarm_learner_core
  LABELS unit)
