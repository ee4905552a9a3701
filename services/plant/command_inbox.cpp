#include "plant/command_inbox.hpp"

namespace flexarm::plant {

void CommandInbox::push(const ilc::ActuatorCommand& command, std::uint64_t arrival_ns) noexcept {
  std::lock_guard<std::mutex> lock(mutex_);
  if (size_ == kCapacity) {
    head_ = (head_ + 1) % kCapacity;
    --size_;
    ++dropped_;
  }
  StampedCommand& slot = ring_[(head_ + size_) % kCapacity];
  slot.command = command;
  slot.arrival_ns = arrival_ns;
  ++size_;
}

std::size_t CommandInbox::takeAll(Batch& out) noexcept {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::size_t n = size_;
  for (std::size_t i = 0; i < n; ++i) out[i] = ring_[(head_ + i) % kCapacity];
  head_ = 0;
  size_ = 0;
  return n;
}

std::size_t CommandInbox::size() const noexcept {
  std::lock_guard<std::mutex> lock(mutex_);
  return size_;
}

std::uint64_t CommandInbox::dropped() const noexcept {
  std::lock_guard<std::mutex> lock(mutex_);
  return dropped_;
}

}  // namespace flexarm::plant
