# flexarm-bridge: every topic, live, over the Foxglove WebSocket protocol and HTTP on one port
# (docs/bridge.md). flexarm_bridge_core is DDS-free (the protocol's messages and frames, the
# client sessions and their byte budgets, the hand-off queue, the HTTP paths; tested in
# tests/services/bridge); bridge_server adds websocketpp on standalone asio (Debian's
# libwebsocketpp-dev, libasio-dev: header-only), bridge_node the DDS readers.
add_library(flexarm_bridge_core STATIC
  foxglove_protocol.cpp client_session.cpp sample_queue.cpp http_files.cpp)
target_include_directories(flexarm_bridge_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(flexarm_bridge_core PUBLIC nlohmann_json::nlohmann_json
  PRIVATE flexarm_warnings)
target_compile_features(flexarm_bridge_core PUBLIC cxx_std_17)

find_path(FLEXARM_WEBSOCKETPP_INCLUDE websocketpp/server.hpp REQUIRED)
find_path(FLEXARM_ASIO_INCLUDE asio.hpp REQUIRED)
# The WebSocket and HTTP server (websocketpp on standalone asio; no DDS).
add_library(flexarm_bridge_server STATIC bridge_server.cpp)
target_include_directories(flexarm_bridge_server SYSTEM PUBLIC ${FLEXARM_WEBSOCKETPP_INCLUDE}
  ${FLEXARM_ASIO_INCLUDE})
target_compile_definitions(flexarm_bridge_server PUBLIC ASIO_STANDALONE)
target_link_libraries(flexarm_bridge_server PUBLIC flexarm_bridge_core spdlog::spdlog
  Threads::Threads PRIVATE flexarm_warnings)

add_executable(flexarm-bridge main.cpp bridge_node.cpp)
target_compile_definitions(flexarm-bridge PRIVATE
  FLEXARM_BRIDGE_WEB_ROOT="${CMAKE_CURRENT_SOURCE_DIR}/web"
  FLEXARM_NPM_DIR="${FLEXARM_NPM_DIR}")
target_link_libraries(flexarm-bridge PRIVATE flexarm_bridge_server flexarm_node flexarm_dds
  flexarm_warnings)
