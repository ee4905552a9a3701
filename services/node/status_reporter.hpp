#pragma once
// StatusReporter: a service's counters, its rate-limited rejection log, and its ServiceStatus
// on flexarm/status (published on every change of ready_trial or of the attempt followed, and
// about once a second).
#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

#include "dds/participant.hpp"
#include "dds/topics.hpp"
#include "dds/writer.hpp"
#include "flexarm_idl/flexarm.h"
#include "protocol/rejection.hpp"

namespace flexarm::node {

/// CLOCK_MONOTONIC in nanoseconds.
std::uint64_t monotonicNs() noexcept;

class StatusReporter {
 public:
  StatusReporter(dds::DdsParticipant& participant, ilc::ServiceRole role, std::uint32_t plant_id);

  void countIn(std::uint64_t n = 1) noexcept { in_ += n; }
  void countOut(std::uint64_t n = 1) noexcept { out_ += n; }

  /// Counts a dropped message and logs "topic: field = value: why" at most once a second per
  /// reporter (the rest are counted and summarised in the next log line).
  void reject(const std::string& topic, const std::string& field, const std::string& value,
              const std::string& why);
  void reject(const protocol::Rejection& r) { reject(r.topic, r.field, r.value, r.why); }

  /// Sets the highest trial this service is ready for and publishes at once.
  void setReadyTrial(std::int32_t trial);
  std::int32_t readyTrial() const noexcept { return ready_.load(); }

  /// Sets the attempt the service follows (ServiceStatus.followed_trial / followed_attempt)
  /// and publishes at once when it changed.
  void setFollowed(std::int32_t trial, std::uint32_t attempt);

  /// Publishes if a second has passed since the last publication.
  void tick();
  /// Publishes now.
  void publish();

  std::uint64_t rejected() const noexcept { return rejected_.load(); }

 private:
  dds::Writer<ilc::ServiceStatus> writer_;
  ilc::ServiceRole role_;
  std::uint32_t plant_id_;
  std::atomic<std::uint64_t> in_{0}, out_{0}, rejected_{0};
  std::atomic<std::int32_t> ready_{-1};
  std::atomic<std::int32_t> followed_trial_{0};
  std::atomic<std::uint32_t> followed_attempt_{0};
  std::mutex mutex_;
  std::string last_error_;
  std::uint64_t suppressed_ = 0;
  std::chrono::steady_clock::time_point last_log_{};
  std::chrono::steady_clock::time_point last_publish_{};
};

}  // namespace flexarm::node
