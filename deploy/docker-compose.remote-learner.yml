# Override: the learner and the recorder on another host than the rig's PC.
#
# On the rig's PC (address RIG, on the lab network):
#   FLEXARM_INTERFACE=RIG docker-compose -f deploy/docker-compose.yml \
#     -f deploy/docker-compose.remote-learner.yml up
#   -> discovery server, plant, controller, estimator, supervisor
# On the learner's PC (address LAB):
#   FLEXARM_INTERFACE=LAB FLEXARM_DISCOVERY_SERVER=RIG:11811 docker-compose \
#     -f deploy/docker-compose.yml -f deploy/docker-compose.remote-learner.yml \
#     --profile learner-host up learner recorder
#   -> learner, recorder (run.db on this host)
# Both hosts use the same image and FLEXARM_DOMAIN. The supervisor waits until the learner
# and the recorder are up, so either side may start first. Between the hosts everything goes
# over UDPv4 (shared memory is only used within a host).
version: "3.9"

services:
  learner:
    profiles: ["learner-host"]

  recorder:
    profiles: ["learner-host"]
