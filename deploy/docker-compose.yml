# flexarm-ilc as containers: one service per process, plus a Fast DDS discovery server.
#
#   docker-compose -f deploy/docker-compose.yml build
#   docker-compose -f deploy/docker-compose.yml up        (the whole experiment on this host)
#   docker-compose -f deploy/docker-compose.yml run --rm monitor   (the live view)
#   the bridge (started with `up`): Foxglove/Lichtblick on ws://127.0.0.1:8765, a browser on
#   http://127.0.0.1:8765/
#
# Every container uses the host's network and IPC namespaces: Fast DDS picks shared memory
# between participants whose host ids (derived from the IPv4 addresses) are equal, and with
# host networking those are all the containers of this host, so they must also share the
# host's /dev/shm, or endpoints match and no data flows. The real-time services (plant,
# controller, estimator) get CAP_SYS_NICE and an rtprio limit for real-time scheduling.
# Discovery goes through the discovery server (profile flexarm_discovery_client); set
# FLEXARM_PARTICIPANT_PROFILE=flexarm_multihost to use multicast discovery instead.
#
# Settings (environment or an .env file beside this one):
#   FLEXARM_DOMAIN              DDS domain id (default 0)
#   FLEXARM_PARTICIPANT_PROFILE participant profile of deploy/profiles/flexarm.xml
#   FLEXARM_DISCOVERY_SERVER    host:port of the discovery server (default 127.0.0.1:11811)
#   FLEXARM_DISCOVERY_LISTEN, FLEXARM_DISCOVERY_PORT  where the discovery server listens
#                               (0.0.0.0, 11811)
#   FLEXARM_INTERFACE           this host's address on the lab network (UDPv4 whitelist);
#                               empty: every interface
#   FLEXARM_CONFIG              experiment YAML inside the image
#   FLEXARM_CLOCK               lockstep (default) or realtime
#   FLEXARM_RESULTS             host folder for run.db (default ./results beside this file)
#   FLEXARM_BRIDGE_BIND, FLEXARM_BRIDGE_PORT  the bridge's address and port (127.0.0.1, 8765)
# To run the learner and the recorder on another host, add docker-compose.remote-learner.yml.
#
# Faults: a service that fails is restarted (restart: on-failure; README "Faults" says what
# each one does when it comes back). It takes a fresh RTPS participant id by itself (the
# lowest one that no live process holds and no killed one left a shared-memory port for), so
# the peers reach it through shared memory again. The learner keeps k and U(k) in
# learner_state/ and the recorder run.db, both in FLEXARM_RESULTS: use a fresh folder per run
# (a restarted learner resumes from what it finds there). The supervisor is not restarted: it
# drives the experiment, and a new one would begin it again from trial 0.
version: "3.9"

x-flexarm: &flexarm
  image: ${FLEXARM_IMAGE:-flexarm-ilc:latest}
  build:
    context: ..
    dockerfile: deploy/Dockerfile
  network_mode: host
  ipc: host
  init: true
  environment:
    FLEXARM_DOMAIN: ${FLEXARM_DOMAIN:-0}
    FLEXARM_PARTICIPANT_PROFILE: ${FLEXARM_PARTICIPANT_PROFILE:-flexarm_discovery_client}
    FLEXARM_DISCOVERY_SERVER: ${FLEXARM_DISCOVERY_SERVER:-127.0.0.1:11811}
    FLEXARM_INTERFACE: ${FLEXARM_INTERFACE:-}

x-restart: &restart
  restart: on-failure

x-realtime: &realtime
  cap_add:
    - SYS_NICE
  ulimits:
    rtprio: 99
    memlock: -1

services:
  discovery:
    <<: [*flexarm, *restart]
    command: ["fast-discovery-server",
              "-x", "flexarm_discovery_server@/opt/flexarm/deploy/profiles/discovery_server.xml",
              "-l", "${FLEXARM_DISCOVERY_LISTEN:-0.0.0.0}", "-p", "${FLEXARM_DISCOVERY_PORT:-11811}"]

  plant:
    <<: [*flexarm, *realtime, *restart]
    command: ["flexarm-plant", "--config", "${FLEXARM_CONFIG:-/opt/flexarm/deploy/config/paper.yaml}",
              "--clock", "${FLEXARM_CLOCK:-lockstep}"]
    depends_on: [discovery]

  controller:
    <<: [*flexarm, *realtime, *restart]
    command: ["flexarm-controller", "--config", "${FLEXARM_CONFIG:-/opt/flexarm/deploy/config/paper.yaml}"]
    depends_on: [discovery]

  estimator:
    <<: [*flexarm, *realtime, *restart]
    command: ["flexarm-estimator", "--config", "${FLEXARM_CONFIG:-/opt/flexarm/deploy/config/paper.yaml}"]
    depends_on: [discovery]

  supervisor:
    <<: *flexarm
    command: ["flexarm-supervisor", "--config", "${FLEXARM_CONFIG:-/opt/flexarm/deploy/config/paper.yaml}"]
    depends_on: [discovery]

  learner:
    <<: [*flexarm, *restart]
    command: ["flexarm-learner", "--config", "${FLEXARM_CONFIG:-/opt/flexarm/deploy/config/paper.yaml}",
              "--state-dir", "/var/lib/flexarm/results/learner_state"]
    volumes:
      - ${FLEXARM_RESULTS:-./results}:/var/lib/flexarm/results

  recorder:
    <<: [*flexarm, *restart]
    command: ["flexarm-recorder", "--config", "${FLEXARM_CONFIG:-/opt/flexarm/deploy/config/paper.yaml}",
              "--db", "/var/lib/flexarm/results/run.db", "--udp-only"]
    volumes:
      - ${FLEXARM_RESULTS:-./results}:/var/lib/flexarm/results

  # Every topic live for Foxglove/Lichtblick (ws://HOST:PORT) and a browser (http://HOST:PORT/),
  # read-only (docs/bridge.md). FLEXARM_BRIDGE_BIND 0.0.0.0 serves the lab network.
  bridge:
    <<: [*flexarm, *restart]
    command: ["flexarm-bridge", "--config", "${FLEXARM_CONFIG:-/opt/flexarm/deploy/config/paper.yaml}",
              "--bind", "${FLEXARM_BRIDGE_BIND:-127.0.0.1}", "--port", "${FLEXARM_BRIDGE_PORT:-8765}",
              "--udp-only"]
    depends_on: [discovery]

  monitor:
    <<: *flexarm
    profiles: ["tools"]
    environment:
      FLEXARM_DOMAIN: ${FLEXARM_DOMAIN:-0}
      FLEXARM_PARTICIPANT_PROFILE: ${FLEXARM_MONITOR_PROFILE:-flexarm_discovery_super_client}
      FLEXARM_DISCOVERY_SERVER: ${FLEXARM_DISCOVERY_SERVER:-127.0.0.1:11811}
      FLEXARM_INTERFACE: ${FLEXARM_INTERFACE:-}
    command: ["flexarm-monitor", "--config", "${FLEXARM_CONFIG:-/opt/flexarm/deploy/config/paper.yaml}"]
    stdin_open: true
    tty: true
