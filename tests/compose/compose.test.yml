# Override of deploy/docker-compose.yml for tests/compose/compose_test.sh: every service reads
# the test's experiment config (a copy of paper.yaml with fewer iterations) from
# FLEXARM_TEST_CONFIG_DIR, mounted read-only at /etc/flexarm; FLEXARM_CONFIG points there.
version: "3.9"

x-config: &config
  volumes:
    - ${FLEXARM_TEST_CONFIG_DIR:?}:/etc/flexarm:ro

# podman 4.3 (compat API): a container given ulimits (rtprio, memlock: the real-time
# services) gets podman's own nofile and nproc defaults (1048576) instead of containers.conf's
# default_ulimits, above this machine's hard limits: runc then fails with "error setting
# rlimit type 7"; the file's rtprio 99 and memlock -1 fail the same way where the hard limits
# are lower (type 14, 8). Give them this machine's hard limits (compose_test.sh reads them;
# lockstep needs no real-time priority).
x-realtime: &realtime
  volumes:
    - ${FLEXARM_TEST_CONFIG_DIR:?}:/etc/flexarm:ro
  ulimits:
    nofile: {soft: 1024, hard: 1024}
    nproc: {soft: 1024, hard: 1024}
    rtprio:
      soft: 0
      hard: ${FLEXARM_TEST_RTPRIO:?}
    memlock:
      soft: ${FLEXARM_TEST_MEMLOCK:?}
      hard: ${FLEXARM_TEST_MEMLOCK:?}

services:
  plant: *realtime
  controller: *realtime
  estimator: *realtime
  supervisor: *config
  bridge: *config
  learner:
    volumes:
      - ${FLEXARM_TEST_CONFIG_DIR:?}:/etc/flexarm:ro
      - ${FLEXARM_RESULTS:?}:/var/lib/flexarm/results
  recorder:
    volumes:
      - ${FLEXARM_TEST_CONFIG_DIR:?}:/etc/flexarm:ro
      - ${FLEXARM_RESULTS:?}:/var/lib/flexarm/results
