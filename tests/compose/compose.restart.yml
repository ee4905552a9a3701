# Added for the restart case of tests/compose/compose_test.sh: the supervisor waits 3 s from
# "all services up" to trial 0, the window in which the test freezes the learner.
version: "3.9"

services:
  supervisor:
    command: ["flexarm-supervisor", "--config", "${FLEXARM_CONFIG:-/opt/flexarm/deploy/config/paper.yaml}",
              "--start-delay", "3"]
