// MatchCount: how many remote endpoints an endpoint is matched with, and a way to wait for it.
// Updated from Fast DDS's matched callbacks; read and waited on by the application.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>

namespace flexarm::dds::detail {

class MatchCount {
 public:
  // Records the current match count (a DDS current_count, never negative in practice;
  // negative values count as 0). Never throws.
  void set(std::int32_t current_count) noexcept;

  // Records an offered/requested incompatible QoS event. Never throws.
  void add_incompatible() noexcept;

  std::size_t current() const noexcept;
  std::uint64_t incompatible() const noexcept;

  // Blocks until current() >= n or the timeout passes; returns whether current() >= n.
  // Never throws.
  bool wait_for_at_least(std::size_t n, std::chrono::milliseconds timeout) const noexcept;

 private:
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  std::size_t current_ = 0;
  std::atomic<std::uint64_t> incompatible_{0};
};

}  // namespace flexarm::dds::detail
