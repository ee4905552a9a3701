// BridgeServer on a loopback port of its own choosing (no DDS): at most --max-clients
// WebSocket clients at once, the next handshake refused with 503 and counted; a place freed by
// a client that leaves is taken by the next. The clients are the raw test client of the
// bridge's end-to-end tests (bridge_ws_client.hpp).
#include "bridge/bridge_server.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "bridge_ws_client.hpp"

namespace {

using flexarm::bridge::BridgeServer;
using flexarm::bridge::BridgeServerOptions;
using flexarm::e2e::RawWsClient;
using namespace std::chrono_literals;

std::vector<flexarm::bridge::Channel> oneChannel() {
  return {{1, "flexarm/sensor", "cdr", "ilc::SensorSample", "module ilc {};", "omgidl"}};
}

// A client connected to `port` that completed the handshake; its response's status line.
std::string handshake(RawWsClient& c, std::uint16_t port) {
  if (!c.connect(port, 5s)) return "no connection";
  const std::string head = c.request("/", std::string("foxglove.websocket.v1"));
  return head.substr(0, head.find("\r\n"));
}

TEST(BridgeServer, RefusesClientsBeyondMaxClientsWithServiceUnavailable) {
  BridgeServerOptions o;
  o.port = 0;
  o.max_clients = 2;
  BridgeServer server(o, oneChannel());

  RawWsClient a, b, c;
  EXPECT_EQ(handshake(a, server.port()), "HTTP/1.1 101 Switching Protocols");
  EXPECT_EQ(handshake(b, server.port()), "HTTP/1.1 101 Switching Protocols");
  EXPECT_EQ(handshake(c, server.port()), "HTTP/1.1 503 Service Unavailable");
  EXPECT_EQ(server.counters().clients, 2u);
  EXPECT_EQ(server.counters().refused, 1u);

  // One leaves: the next may come in (the server sees the close within a moment).
  a.close();
  RawWsClient d;
  std::string status;
  for (int i = 0; i < 50; ++i) {
    RawWsClient probe;
    status = handshake(probe, server.port());
    if (status.find("101") != std::string::npos) break;
    std::this_thread::sleep_for(20ms);
  }
  EXPECT_EQ(status, "HTTP/1.1 101 Switching Protocols");
}

TEST(BridgeServer, AClientBoundOfZeroIsRefusedNamingTheField) {
  BridgeServerOptions o;
  o.max_clients = 0;
  try {
    o.validate();
    FAIL() << "max_clients 0 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_clients 0"), std::string::npos) << e.what();
  }
}

}  // namespace
