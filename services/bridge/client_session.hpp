#pragma once
// ClientSession: what the bridge knows of one WebSocket client, without the socket: its
// subscriptions (client subscription id -> channel id) and its outgoing budget, the bytes
// the client has not read yet, bounded so that a slow client loses messages instead of
// growing the bridge's memory. No I/O, no DDS; not thread-safe (the server's one I/O thread
// owns every session).
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "bridge/foxglove_protocol.hpp"

namespace flexarm::bridge {

// Drops by byte budget: a frame is sent only while what the client has not read yet, plus the
// frame, stays within max_bytes; otherwise it is dropped and counted.
class SendBudget {
 public:
  // max_bytes: the bound on a client's unsent bytes, > 0. Throws std::invalid_argument naming
  // the value when it is 0.
  explicit SendBudget(std::size_t max_bytes);

  // Whether a frame of `frame_bytes` may be queued while `buffered_bytes` are still unsent;
  // counts it as sent or dropped. A frame larger than max_bytes is sent when nothing is
  // buffered (so a large record still reaches a client that reads). Never throws.
  bool admit(std::size_t buffered_bytes, std::size_t frame_bytes) noexcept;

  std::size_t maxBytes() const noexcept { return max_bytes_; }
  std::uint64_t sentFrames() const noexcept { return sent_frames_; }
  std::uint64_t sentBytes() const noexcept { return sent_bytes_; }
  std::uint64_t droppedFrames() const noexcept { return dropped_frames_; }
  std::uint64_t droppedBytes() const noexcept { return dropped_bytes_; }
  // Dropped frames since the last call (for periodic reports). Never throws.
  std::uint64_t takeNewlyDropped() noexcept;

 private:
  std::size_t max_bytes_;
  std::uint64_t sent_frames_ = 0;
  std::uint64_t sent_bytes_ = 0;
  std::uint64_t dropped_frames_ = 0;
  std::uint64_t dropped_bytes_ = 0;
  std::uint64_t reported_dropped_ = 0;
};

class ClientSession {
 public:
  // `channel_ids`: the channels advertised to this client. `max_buffered_bytes` as SendBudget.
  ClientSession(std::vector<std::uint32_t> channel_ids, std::size_t max_buffered_bytes);

  // Applies a subscribe or unsubscribe; returns one error text per part that was refused (an
  // unknown channel, a subscription id in use, a channel already subscribed, an unknown
  // subscription id), the rest applied. kUnsupported: one error naming the op. Throws only
  // std::bad_alloc.
  std::vector<std::string> apply(const ClientMessage& message);

  // The client's subscription ids on `channel_id` (at most one: a client may subscribe to a
  // channel once). Never throws.
  const std::vector<std::uint32_t>& subscriptionsOf(std::uint32_t channel_id) const noexcept;
  std::size_t subscriptionCount() const noexcept { return channel_of_.size(); }

  SendBudget& budget() noexcept { return budget_; }
  const SendBudget& budget() const noexcept { return budget_; }

 private:
  std::map<std::uint32_t, std::vector<std::uint32_t>> subscriptions_;  // channel -> ids
  std::map<std::uint32_t, std::uint32_t> channel_of_;                  // id -> channel
  SendBudget budget_;
};

}  // namespace flexarm::bridge
