# End-to-end: the real binaries, started by flexarm-run on an isolated domain, judged on what
# the recorder stored. Each test has its own DDS domain id.
# What flexarm-run starts: every end-to-end test depends on all of it.
set(FLEXARM_RUN_BINARIES flexarm-run flexarm-plant flexarm-controller flexarm-estimator
  flexarm-learner flexarm-recorder flexarm-supervisor flexarm-identifier)

flexarm_add_test(NAME experiment_e2e_tests
  SOURCES experiment_e2e_test.cpp
  LIBS flexarm_e2e_support flexarm_common
  LABELS e2e)
add_dependencies(experiment_e2e_tests ${FLEXARM_RUN_BINARIES})

# The identification alone through the DDS plant (plant, recorder, identifier), then
# flexarm-identify offline on what was recorded. Domains 145 and 147.
flexarm_add_test(NAME identification_e2e_tests
  SOURCES identification_e2e_test.cpp
  LIBS flexarm_e2e_support flexarm_common flexarm_run_lib
  LABELS e2e)
add_dependencies(identification_e2e_tests flexarm-plant flexarm-recorder flexarm-identifier
  flexarm-identify)

# Malformed messages on every topic while the experiment runs (flexarm-inject), against an
# undisturbed run. Domains 180-181.
flexarm_add_test(NAME badinput_e2e_tests
  SOURCES badinput_e2e_test.cpp
  LIBS flexarm_e2e_support
  LABELS badinput)
add_dependencies(badinput_e2e_tests ${FLEXARM_RUN_BINARIES} flexarm-inject)

# A 60 s trial at 1 kHz (N = 60000) through every service, Riccati solver. Domain 151.
flexarm_add_test(NAME long_trial_e2e_tests
  SOURCES long_trial_e2e_test.cpp
  LIBS flexarm_e2e_support
  LABELS e2e)
add_dependencies(long_trial_e2e_tests ${FLEXARM_RUN_BINARIES})

# The experiment with DDS Security (flexarm-run --secure; secure-init runs first). Domain 188.
flexarm_add_test(NAME secure_e2e_tests
  SOURCES secure_e2e_test.cpp
  LIBS flexarm_e2e_support
  LABELS security)
add_dependencies(secure_e2e_tests ${FLEXARM_RUN_BINARIES})

# Faults: a service killed with SIGKILL mid-experiment (learner, controller, recorder, plant),
# restarted by flexarm-run, the learner and the recorder, the plant and the controller, the
# plant and the recorder killed together, and the recorder stopped (SIGSTOP) mid-trial,
# each against an undisturbed run (domains 201-206, 208, 209 and 211-216, 218, 219);
# and the controller killed under the realtime clock (domain 207).
# Writes
# faults_report.json beside the test binary (tools/lab faults prints it).
flexarm_add_test(NAME faults_e2e_tests
  SOURCES faults_e2e_test.cpp
  LIBS flexarm_e2e_support
  LABELS faults)
target_compile_definitions(faults_e2e_tests PRIVATE
  FLEXARM_FAULTS_REPORT="${CMAKE_BINARY_DIR}/faults_report.json")
add_dependencies(faults_e2e_tests ${FLEXARM_RUN_BINARIES})

# A run that cannot go on ends (flexarm-run stops it, names the service and its last error,
# exits 3): a service refusing its command line, failing at every start, killed without
# restarts, and the supervisor giving up. Domains 221-224.
flexarm_add_test(NAME run_failure_e2e_tests
  SOURCES run_failure_e2e_test.cpp
  LIBS flexarm_e2e_support
  LABELS faults)
add_dependencies(run_failure_e2e_tests ${FLEXARM_RUN_BINARIES})

# A lab of several rigs in one run (flexarm-run --plants 4): each rig identified, designed and
# learnt on its own, one learner and one recorder; one rig's plant killed; a second plant
# with one rig's id, and a plant outside the lab. Domains 230-232 and 225.
flexarm_add_test(NAME many_rigs_e2e_tests
  SOURCES many_rigs_e2e_test.cpp
  LIBS flexarm_e2e_support flexarm_common
  LABELS e2e)
add_dependencies(many_rigs_e2e_tests ${FLEXARM_RUN_BINARIES})

# The recorder's run.mcap of a short experiment, read with the MCAP test reader and compared
# with run.db. Domain 200.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(ZLIB REQUIRED IMPORTED_TARGET zlib)
flexarm_add_test(NAME mcap_e2e_tests
  SOURCES mcap_e2e_test.cpp
  LIBS flexarm_e2e_support flexarm_dds PkgConfig::ZSTD PkgConfig::LZ4 PkgConfig::ZLIB
  LABELS e2e)
target_include_directories(mcap_e2e_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/services/recorder)
add_dependencies(mcap_e2e_tests ${FLEXARM_RUN_BINARIES})

# The realtime clock at 62.5 Hz against lockstep (about 30 s of wall time: label "realtime"),
# and the plant's timing in run.mcap (read with the MCAP test reader). Domains 130-131.
flexarm_add_test(NAME realtime_e2e_tests
  SOURCES realtime_e2e_test.cpp
  LIBS flexarm_e2e_support flexarm_common flexarm_dds PkgConfig::ZSTD PkgConfig::LZ4
    PkgConfig::ZLIB
  LABELS realtime)
target_include_directories(realtime_e2e_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/services/recorder)
add_dependencies(realtime_e2e_tests ${FLEXARM_RUN_BINARIES})

# run.mcap read by the viewers' own npm libraries (tools/npm/mcap_dump.mjs, packages installed
# by tools/lab deps into FLEXARM_NPM_DIR) and compared with run.db: a normal run, a killed and
# restarted recorder, the export of an old run.db (flexarm-export-mcap). Domains 174-176.
flexarm_add_test(NAME mcap_npm_e2e_tests
  SOURCES mcap_npm_e2e_test.cpp
  LIBS flexarm_e2e_support flexarm_idl
  LABELS "e2e;npm")
target_compile_definitions(mcap_npm_e2e_tests PRIVATE FLEXARM_NPM_DIR="${FLEXARM_NPM_DIR}")
add_dependencies(mcap_npm_e2e_tests ${FLEXARM_RUN_BINARIES} flexarm-export-mcap)

# flexarm-run --capture: tshark on lo during a short experiment, its RTPS dissector reading
# the flexarm/sensor samples back from the file. Domain 169.
flexarm_add_test(NAME capture_e2e_tests
  SOURCES capture_e2e_test.cpp
  LIBS flexarm_e2e_support
  LABELS "e2e;capture")
add_dependencies(capture_e2e_tests ${FLEXARM_RUN_BINARIES})

# flexarm-bridge beside a short experiment (flexarm-run --bridge): a Foxglove client
# (tools/npm/bridge_client.mjs, Node) against run.db, a client that never reads, bad clients
# and HTTP. Domains 156-158, ports 28156-28158.
flexarm_add_test(NAME bridge_e2e_tests
  SOURCES bridge_e2e_test.cpp
  LIBS flexarm_e2e_support flexarm_dds
  LABELS e2e)
target_compile_definitions(bridge_e2e_tests PRIVATE FLEXARM_NPM_DIR="${FLEXARM_NPM_DIR}")
add_dependencies(bridge_e2e_tests ${FLEXARM_RUN_BINARIES} flexarm-bridge)

# The bridge's page in headless Chromium during a run (flexarm-run --bridge), driven through
# the DevTools protocol (tools/npm/page_check.mjs); keeps its screenshot. Domain 170.
flexarm_add_test(NAME page_e2e_tests
  SOURCES page_e2e_test.cpp
  LIBS flexarm_e2e_support
  LABELS e2e)
target_compile_definitions(page_e2e_tests PRIVATE FLEXARM_NPM_DIR="${FLEXARM_NPM_DIR}")
add_dependencies(page_e2e_tests ${FLEXARM_RUN_BINARIES} flexarm-bridge)
