# The docker-compose deployment run for real on podman (compose_test.sh says how): the image
# once (fixture compose_image), then each case on its own DDS domain, one at a time
# (RESOURCE_LOCK: they share the podman storage). compose_image runs first and alone
# (COST, RUN_SERIAL): its apt, dpkg and podman's layer commits load both cores, and beside it
# a realtime trial 0 of MonitorE2E was aborted at its first samples, repeated and given up
# within 60 ms. Its compiles are the host build's, from ccache. Each skips (77) with the
# reason where podman or debootstrap cannot run.
add_test(NAME compose_image
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/compose_test.sh image ${CMAKE_BINARY_DIR}/bin
    ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/work_image 0)
set_tests_properties(compose_image PROPERTIES
  LABELS compose SKIP_RETURN_CODE 77 TIMEOUT 1800 FIXTURES_SETUP compose_image
  RESOURCE_LOCK flexarm_compose COST 100000 RUN_SERIAL TRUE)
set(compose_cases lab restart remote)
set(compose_domain 121)
foreach(case ${compose_cases})
  add_test(NAME compose_${case}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/compose_test.sh ${case} ${CMAKE_BINARY_DIR}/bin
      ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/work_${case} ${compose_domain})
  set_tests_properties(compose_${case} PROPERTIES
    LABELS compose SKIP_RETURN_CODE 77 TIMEOUT 400 FIXTURES_REQUIRED compose_image
    RESOURCE_LOCK flexarm_compose)
  math(EXPR compose_domain "${compose_domain} + 1")
endforeach()
