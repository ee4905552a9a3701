#pragma once
// BridgeNode: flexarm-bridge's DDS side. One participant that reads every topic of
// dds::all_topics() (the loop topics with the recorder's reader profile, best effort and a
// deep history, so the bridge never slows the loop; the others with their ordinary reader
// profile), and a BridgeServer that serves them as Foxglove channels: one channel per topic,
// ids from 1 in the order of all_topics(), encoding "cdr", schema the IDL text (omgidl) and
// schema name the DDS type name, as the recorder's run.mcap has them.
//
// The DDS listeners only queue the samples (dds::Reader, ReaderMode::Queue, one Notifier);
// run()'s loop takes them, serializes each with its PubSubType (the bytes on the wire, as in
// run.mcap) and offers it to the server, which never blocks.
#include <memory>
#include <vector>

#include "bridge/bridge_server.hpp"
#include "bridge/foxglove_protocol.hpp"
#include "node/service_options.hpp"

namespace flexarm::bridge {

// The channels of every topic of dds::all_topics(), ids 1, 2, ... in its order. Throws only
// std::bad_alloc.
std::vector<Channel> topicChannels();

class BridgeNode {
 public:
  // Creates the participant (security identity "monitor" when options.security_dir is set:
  // subscribe-only, every topic), the readers and the server. Throws what DdsParticipant,
  // Reader and BridgeServer throw (std::runtime_error naming what failed).
  BridgeNode(const node::ServiceOptions& options, BridgeServerOptions server);
  ~BridgeNode();
  BridgeNode(const BridgeNode&) = delete;
  BridgeNode& operator=(const BridgeNode&) = delete;

  // Forwards samples until node::stopRequested(); returns the exit status (0). Never throws.
  int run() noexcept;

  std::uint16_t port() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace flexarm::bridge
