# LearnerCore without DDS.
flexarm_add_test(NAME learner_core_tests
  SOURCES learner_core_test.cpp
  LIBS flexarm_learner_core
  LABELS unit)
