#pragma once
// SampleQueue: the hand-off from the thread that takes the DDS samples to the server's I/O
// thread, bounded in bytes. A sample that does not fit is dropped and counted, so a stalled
// I/O thread never grows the bridge's memory without bound and never blocks the DDS side.
// Thread-safe.
#include <cstddef>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>
#include <vector>

namespace flexarm::bridge {

// One DDS sample on its way to the clients: its channel, when it was taken (ns since the Unix
// epoch) and its CDR bytes (encapsulation header included).
struct OutgoingSample {
  std::uint32_t channel_id = 0;
  std::uint64_t receive_time_ns = 0;
  std::string cdr;
};

class SampleQueue {
 public:
  // max_bytes: the bound on the CDR bytes held, > 0. Throws std::invalid_argument naming the
  // value when it is 0.
  explicit SampleQueue(std::size_t max_bytes);

  enum class Push { kQueued, kQueuedFirst, kDropped };
  // Appends `sample` when its bytes fit beside those held (an empty queue takes any one
  // sample); kQueuedFirst: the queue was empty, so the consumer must be woken. Throws only
  // std::bad_alloc.
  Push push(OutgoingSample sample);

  // Everything held, oldest first, removed. Throws only std::bad_alloc.
  std::vector<OutgoingSample> takeAll();

  std::size_t heldBytes() const noexcept;
  std::uint64_t pushed() const noexcept;   // queued since construction
  std::uint64_t dropped() const noexcept;  // refused since construction

 private:
  const std::size_t max_bytes_;
  mutable std::mutex mutex_;
  std::deque<OutgoingSample> queue_;
  std::size_t held_bytes_ = 0;
  std::uint64_t pushed_ = 0;
  std::uint64_t dropped_ = 0;
};

}  // namespace flexarm::bridge
