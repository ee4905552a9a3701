// Notifier: "wake me when any of these readers got data".
//
// A generation counter behind a mutex and a condition variable. Readers bump it after queueing
// a sample; a loop that serves several readers passes one Notifier to all of them and waits on
// it:
//
//   auto notifier = std::make_shared<Notifier>();
//   Reader<ilc::SensorSample> sensor(p, topic::kSensor, profile::kLoopReader,
//                                     ReaderMode::Latest, notifier);
//   Reader<ilc::TrialControl> control(p, topic::kTrialControl, profile::kControlReader,
//                                      ReaderMode::Queue, notifier);
//   for (;;) {
//     const std::uint64_t seen = notifier->generation();  // read before draining
//     ... sensor.try_pop(), control.drain() ...
//     notifier->wait_for_change(seen, 100ms);
//   }
//
// Reading the generation before draining makes the wait race-free: a sample that arrives
// after the drain has bumped the counter past `seen`, so the wait returns at once.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>

namespace flexarm::dds {

class Notifier {
 public:
  Notifier() = default;
  Notifier(const Notifier&) = delete;
  Notifier& operator=(const Notifier&) = delete;

  // Bumps the generation and wakes every waiter. Never throws; cheap (called from listeners).
  void notify() noexcept;

  // The number of notify() calls so far. Never throws.
  std::uint64_t generation() const noexcept;

  // Blocks until generation() differs from `seen` or until `deadline`; returns whether it
  // differs. Never throws.
  bool wait_until_change(std::uint64_t seen,
                         std::chrono::steady_clock::time_point deadline) const noexcept;

  // As wait_until_change, with a relative timeout. Never throws.
  bool wait_for_change(std::uint64_t seen, std::chrono::milliseconds timeout) const noexcept;

 private:
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  std::uint64_t generation_ = 0;
};

}  // namespace flexarm::dds
