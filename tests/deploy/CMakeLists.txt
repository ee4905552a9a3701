# deploy/: the Dockerfile and the compose files (checked without a container engine).
flexarm_add_test(NAME deploy_compose_tests
  SOURCES compose_test.cpp
  LIBS yaml-cpp
  LABELS deploy)
add_dependencies(deploy_compose_tests flexarm-plant flexarm-controller flexarm-estimator
  flexarm-learner flexarm-recorder flexarm-supervisor flexarm-bridge flexarm-monitor)

# FLEXARM_INTERFACE and FLEXARM_DISCOVERY_SERVER on top of the participant profiles
# (127.0.0.1 only, domain 166).
flexarm_add_test(NAME deploy_participant_tests
  SOURCES participant_deployment_test.cpp
  LIBS flexarm_dds
  LABELS deploy)
