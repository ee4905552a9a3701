#include "bridge/sample_queue.hpp"

#include <stdexcept>
#include <utility>

namespace flexarm::bridge {

SampleQueue::SampleQueue(std::size_t max_bytes) : max_bytes_(max_bytes) {
  if (max_bytes == 0) throw std::invalid_argument("sample queue: max_bytes 0 (must be > 0)");
}

SampleQueue::Push SampleQueue::push(OutgoingSample sample) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::size_t n = sample.cdr.size();
  const bool first = queue_.empty();
  if (!first && (held_bytes_ > max_bytes_ || n > max_bytes_ - held_bytes_)) {
    ++dropped_;
    return Push::kDropped;
  }
  queue_.push_back(std::move(sample));
  held_bytes_ += n;
  ++pushed_;
  return first ? Push::kQueuedFirst : Push::kQueued;
}

std::vector<OutgoingSample> SampleQueue::takeAll() {
  std::vector<OutgoingSample> out;
  std::lock_guard<std::mutex> lock(mutex_);
  out.reserve(queue_.size());
  for (OutgoingSample& s : queue_) out.push_back(std::move(s));
  queue_.clear();
  held_bytes_ = 0;
  return out;
}

std::size_t SampleQueue::heldBytes() const noexcept {
  std::lock_guard<std::mutex> lock(mutex_);
  return held_bytes_;
}

std::uint64_t SampleQueue::pushed() const noexcept {
  std::lock_guard<std::mutex> lock(mutex_);
  return pushed_;
}

std::uint64_t SampleQueue::dropped() const noexcept {
  std::lock_guard<std::mutex> lock(mutex_);
  return dropped_;
}

}  // namespace flexarm::bridge
