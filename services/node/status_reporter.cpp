#include "node/status_reporter.hpp"

#include <spdlog/spdlog.h>
#include <time.h>

namespace flexarm::node {

std::uint64_t monotonicNs() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000000ull +
         static_cast<std::uint64_t>(ts.tv_nsec);
}

StatusReporter::StatusReporter(dds::DdsParticipant& participant, ilc::ServiceRole role,
                               std::uint32_t plant_id)
    : writer_(participant, dds::topic::kStatus, dds::profile::kStatusWriter),
      role_(role),
      plant_id_(plant_id) {}

void StatusReporter::reject(const std::string& topic, const std::string& field,
                            const std::string& value, const std::string& why) {
  ++rejected_;
  std::lock_guard<std::mutex> lock(mutex_);
  last_error_ = topic + ": " + field + " = " + value + ": " + why;
  if (last_error_.size() > 255) last_error_.resize(255);
  const auto now = std::chrono::steady_clock::now();
  if (now - last_log_ >= std::chrono::seconds(1)) {
    if (suppressed_ > 0)
      spdlog::warn("rejected {} (and {} more since the last report)", last_error_, suppressed_);
    else
      spdlog::warn("rejected {}", last_error_);
    suppressed_ = 0;
    last_log_ = now;
  } else {
    ++suppressed_;
  }
}

void StatusReporter::setReadyTrial(std::int32_t trial) {
  ready_.store(trial);
  publish();
}

void StatusReporter::setFollowed(std::int32_t trial, std::uint32_t attempt) {
  if (followed_trial_.load() == trial && followed_attempt_.load() == attempt) return;
  followed_trial_.store(trial);
  followed_attempt_.store(attempt);
  publish();
}

void StatusReporter::tick() {
  const auto now = std::chrono::steady_clock::now();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (now - last_publish_ < std::chrono::seconds(1)) return;
  }
  publish();
}

void StatusReporter::publish() {
  ilc::ServiceStatus s;
  s.role(role_);
  s.plant_id(plant_id_);
  s.stamp_ns(monotonicNs());
  s.ready_trial(ready_.load());
  s.messages_in(in_.load());
  s.messages_out(out_.load());
  s.messages_rejected(rejected_.load());
  s.followed_trial(followed_trial_.load());
  s.followed_attempt(followed_attempt_.load());
  {
    std::lock_guard<std::mutex> lock(mutex_);
    s.last_error(last_error_);
    last_publish_ = std::chrono::steady_clock::now();
  }
  writer_.write(s);
}

}  // namespace flexarm::node
