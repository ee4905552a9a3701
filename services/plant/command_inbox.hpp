#pragma once
// CommandInbox: hands ActuatorCommands from the DDS listener thread to the plant's loop
// thread, each stamped with its arrival time (CLOCK_MONOTONIC ns, taken by the listener as it
// takes the sample), without allocating.
//
// A fixed ring of `capacity` entries behind a mutex. push() runs in the listener thread and
// never blocks for long (the loop holds the lock only to copy entries out); when the ring is
// full the oldest entry is dropped and counted. The loop takes entries in arrival order with
// takeAll(), which copies into a caller-owned array, so the loop path does not allocate either.
#include <array>
#include <cstddef>
#include <cstdint>
#include <mutex>

#include "flexarm_idl/flexarm.h"

namespace flexarm::plant {

struct StampedCommand {
  ilc::ActuatorCommand command;
  std::uint64_t arrival_ns = 0;
};

class CommandInbox {
 public:
  static constexpr std::size_t kCapacity = 16;
  using Batch = std::array<StampedCommand, kCapacity>;

  CommandInbox() = default;
  CommandInbox(const CommandInbox&) = delete;
  CommandInbox& operator=(const CommandInbox&) = delete;

  /// Listener thread: stores `command` received at `arrival_ns`. Never throws.
  void push(const ilc::ActuatorCommand& command, std::uint64_t arrival_ns) noexcept;

  /// Loop thread: moves every stored entry, oldest first, into `out`; returns how many.
  /// Never throws.
  std::size_t takeAll(Batch& out) noexcept;

  /// Entries held now. Never throws.
  std::size_t size() const noexcept;

  /// Entries dropped because the ring was full, since construction. Never throws.
  std::uint64_t dropped() const noexcept;

 private:
  mutable std::mutex mutex_;
  Batch ring_{};
  std::size_t head_ = 0;  ///< index of the oldest entry
  std::size_t size_ = 0;
  std::uint64_t dropped_ = 0;
};

}  // namespace flexarm::plant
