# flexarm-bridge's DDS-free units: the Foxglove protocol's messages and frames, the checks of
# what a client sends, the client sessions and their byte budgets, the hand-off queue and the
# HTTP paths.
flexarm_add_test(NAME bridge_units_tests
  SOURCES foxglove_protocol_test.cpp client_session_test.cpp sample_queue_test.cpp
    http_files_test.cpp
  LIBS flexarm_bridge_core
  LABELS unit)

# BridgeServer itself on a loopback port it picks (no DDS): the client bound.
flexarm_add_test(NAME bridge_server_tests
  SOURCES bridge_server_test.cpp
  LIBS flexarm_bridge_server
  LABELS unit)
target_include_directories(bridge_server_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
