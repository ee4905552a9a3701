#pragma once
// BridgeServer: the WebSocket and HTTP server of flexarm-bridge on one TCP port, speaking the
// Foxglove WebSocket protocol (foxglove_protocol.hpp) to any number of clients and serving
// the web root over HTTP (http_files.hpp). websocketpp on standalone asio, one I/O thread of
// its own, which owns every client session.
//
// Samples come in through offer() from any thread into a SampleQueue bounded in bytes; the
// I/O thread sends each to the clients subscribed to its channel, each client within its own
// byte budget (ClientSession::budget(), measured with websocketpp's get_buffered_amount()).
// So a client that reads slowly or not at all loses messages (counted per client and in all,
// logged every report period and at its disconnect) and never slows the caller or grows the
// memory without bound. What one client can hold: its budget in websocketpp's send queue,
// the batch being written (at most the budget and one frame), and the socket's kernel send
// buffer (SO_SNDBUF fixed at 128 KiB, which Linux doubles).
//
// A client must ask for the subprotocol foxglove.websocket.v1 in its handshake (others are
// refused, logged). On connect it gets serverInfo (name "flexarm-bridge", capabilities
// ["time"]) and one advertise of every channel; it may subscribe and unsubscribe. An op of
// the protocol the bridge does not offer is answered with an error status. Garbage (not JSON,
// no or an unknown op, a missing or ill-typed field, a binary frame, a frame above
// max_frame_bytes) is answered with an error status and the client is disconnected; the log
// line names what was wrong.
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bridge/foxglove_protocol.hpp"
#include "bridge/sample_queue.hpp"

namespace flexarm::bridge {

struct BridgeServerOptions {
  std::string bind_address = "127.0.0.1";          // an IPv4 or IPv6 address
  std::uint16_t port = 8765;                       // 0: any free port (see port())
  std::filesystem::path web_root;                  // GET / and /<file>
  std::filesystem::path vendor_dir;                // GET /vendor/<file>
  std::size_t max_client_buffer_bytes = 4u << 20;  // per client: unsent bytes at most
  std::size_t max_queue_bytes = 16u << 20;         // the hand-off queue's CDR bytes at most
  std::size_t max_frame_bytes = 64u << 10;         // a client's frame at most
  std::size_t max_clients = 16;  // connected at once; the next handshake is refused (503)
  std::chrono::milliseconds time_period{250};      // Time frames
  std::chrono::milliseconds report_period{5000};   // drop reports in the log
  // serverInfo's metadata: what no topic carries and a viewer needs (the bridge's main: K,
  // the last trial, T and the reference, which the page draws e_k against).
  std::map<std::string, std::string> metadata;

  // Throws std::invalid_argument naming the field and its value: an empty bind address, a
  // buffer, queue, frame or client bound of 0, a period <= 0.
  void validate() const;
};

// Totals of a server, over every client it had.
struct BridgeCounters {
  std::uint64_t clients = 0;         // connections accepted (handshake done)
  std::uint64_t offered = 0;         // samples given to offer()
  std::uint64_t queue_dropped = 0;   // refused by the full hand-off queue
  std::uint64_t sent = 0;            // Message Data frames queued for a client
  std::uint64_t client_dropped = 0;  // Message Data frames dropped for a client over budget
  std::uint64_t refused = 0;         // handshakes refused, clients disconnected for bad input
};

class BridgeServer {
 public:
  // Listens on options.bind_address:options.port and starts the I/O thread. `channels`: what
  // every client is advertised (ids unique). Throws std::invalid_argument as
  // BridgeServerOptions::validate(), and std::runtime_error naming the address, the port and
  // the reason when it cannot listen (e.g. "address already in use").
  BridgeServer(BridgeServerOptions options, std::vector<Channel> channels);
  // Closes every connection (going away), stops the I/O thread and logs the totals.
  ~BridgeServer();
  BridgeServer(const BridgeServer&) = delete;
  BridgeServer& operator=(const BridgeServer&) = delete;

  // Hands a sample to the I/O thread; dropped (counted) when the hand-off queue is full.
  // Thread-safe; never blocks on a client; never throws.
  void offer(OutgoingSample sample) noexcept;

  // The port listened on (options.port, or the one chosen for 0).
  std::uint16_t port() const noexcept { return port_; }
  // A snapshot of the totals. Thread-safe, never throws.
  BridgeCounters counters() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::uint16_t port_ = 0;
};

}  // namespace flexarm::bridge
