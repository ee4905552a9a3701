# The experiment on two hosts: network namespaces joined by a veth pair, each with its own
# /dev/shm (multihost_test.sh says how). Needs root (CI runs as root); elsewhere each test
# reports itself skipped with the reason. One at a time (RESOURCE_LOCK): the bad-link case
# compares wall times, and every case builds its own namespaces.
set(multihost_cases multicast discovery_server bad_link late_restart many_rigs)
set(multihost_domain 160)
foreach(case ${multihost_cases})
  add_test(NAME multihost_${case}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/multihost_test.sh ${case} ${CMAKE_BINARY_DIR}/bin
      ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/work_${case} ${multihost_domain})
  set_tests_properties(multihost_${case} PROPERTIES
    LABELS multihost SKIP_RETURN_CODE 77 TIMEOUT 150 RESOURCE_LOCK flexarm_netns)
  math(EXPR multihost_domain "${multihost_domain} + 1")
endforeach()
