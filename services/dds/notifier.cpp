#include "dds/notifier.hpp"

namespace flexarm::dds {

void Notifier::notify() noexcept {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++generation_;
  }
  changed_.notify_all();
}

std::uint64_t Notifier::generation() const noexcept {
  std::lock_guard<std::mutex> lock(mutex_);
  return generation_;
}

bool Notifier::wait_until_change(std::uint64_t seen,
                                 std::chrono::steady_clock::time_point deadline) const noexcept {
  std::unique_lock<std::mutex> lock(mutex_);
  return changed_.wait_until(lock, deadline, [&] { return generation_ != seen; });
}

bool Notifier::wait_for_change(std::uint64_t seen,
                               std::chrono::milliseconds timeout) const noexcept {
  return wait_until_change(seen, std::chrono::steady_clock::now() + timeout);
}

}  // namespace flexarm::dds
