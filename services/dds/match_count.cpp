#include "dds/match_count.hpp"

namespace flexarm::dds::detail {

void MatchCount::set(std::int32_t current_count) noexcept {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    current_ = current_count > 0 ? static_cast<std::size_t>(current_count) : 0;
  }
  changed_.notify_all();
}

void MatchCount::add_incompatible() noexcept {
  incompatible_.fetch_add(1, std::memory_order_relaxed);
}

std::size_t MatchCount::current() const noexcept {
  std::lock_guard<std::mutex> lock(mutex_);
  return current_;
}

std::uint64_t MatchCount::incompatible() const noexcept {
  return incompatible_.load(std::memory_order_relaxed);
}

bool MatchCount::wait_for_at_least(std::size_t n,
                                   std::chrono::milliseconds timeout) const noexcept {
  std::unique_lock<std::mutex> lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] { return current_ >= n; });
}

}  // namespace flexarm::dds::detail
