#include "recorder/recorder_checks.hpp"

#include <string>

#include "config/experiment_config.hpp"
#include "flexarm_idl/names.hpp"
#include "protocol/record_checks.hpp"

namespace flexarm::recorder {
namespace {

protocol::Rejection rejection(const char* topic, std::string field, std::string value,
                              std::string why) {
  return protocol::Rejection{topic, std::move(field), std::move(value), std::move(why)};
}

const char* topicName(LiveOrder::Topic t) {
  switch (t) {
    case LiveOrder::Topic::kSensor:
      return protocol::topic::kSensor;
    case LiveOrder::Topic::kCommand:
      return protocol::topic::kCommand;
    case LiveOrder::Topic::kArmEstimate:
      return protocol::topic::kArmEstimate;
  }
  return "?";
}

}  // namespace

std::uint32_t TrialBounds::samplesOf(std::int32_t trial) const noexcept {
  return trial == kIdentificationTrial && identification_samples > 0 ? identification_samples
                                                                     : samples;
}

std::optional<protocol::Rejection> checkTrial(const TrialBounds& b, const char* topic,
                                              std::int32_t trial, const char* field) {
  if (trial == kIdentificationTrial && b.identification_samples == 0) {
    return rejection(topic, field, std::to_string(trial),
                     "the identification trial, refused: the config's identification.duration "
                     "is not a whole number of samples");
  }
  if (trial < kIdentificationTrial || trial > b.iterations) {
    return rejection(topic, field, std::to_string(trial),
                     "outside the run's trials -1 .. K = " + std::to_string(b.iterations));
  }
  return std::nullopt;
}

std::optional<protocol::Rejection> checkAttemptOf(const TrialBounds& b, const char* topic,
                                                  std::int32_t trial, std::uint32_t attempt) {
  if (auto r = checkTrial(b, topic, trial)) return r;
  if (attempt == 0) return rejection(topic, "attempt", "0", "attempts start at 1");
  return std::nullopt;
}

std::optional<protocol::Rejection> checkIteration(const TrialBounds& b, std::int32_t iteration) {
  if (iteration < 0 || iteration > b.iterations + 1) {
    return rejection(protocol::topic::kIlcInput, "iteration", std::to_string(iteration),
                     "outside the run's inputs 0 .. K + 1 = " + std::to_string(b.iterations + 1));
  }
  return std::nullopt;
}

std::optional<protocol::Rejection> checkStateTrial(const TrialBounds& b, std::int32_t trial) {
  if (trial < kIdentificationTrial || trial > b.iterations) {
    return rejection(protocol::topic::kTrialState, "trial", std::to_string(trial),
                     "outside the run's trials -1 .. K = " + std::to_string(b.iterations));
  }
  return std::nullopt;
}

std::optional<protocol::Rejection> checkStatus(const TrialBounds& b, const ilc::ServiceStatus& m) {
  constexpr const char* kTopic = "flexarm/status";
  if (std::string(ilc::name(m.role())) == "unknown") {
    return rejection(kTopic, "role", std::to_string(static_cast<std::uint32_t>(m.role())),
                     "unknown role");
  }
  if (m.ready_trial() < kIdentificationTrial || m.ready_trial() > b.iterations + 1) {
    return rejection(kTopic, "ready_trial", std::to_string(m.ready_trial()),
                     "outside -1 .. K + 1 = " + std::to_string(b.iterations + 1));
  }
  return std::nullopt;
}

std::optional<protocol::Rejection> checkAnswersASample(const ilc::ActuatorCommand& m) {
  if (m.sensor_stamp_ns() != 0) return std::nullopt;
  return rejection(protocol::topic::kCommand, "sensor_stamp_ns", "0",
                   "answers no sample (the controller's stale-timeout command)");
}

LiveOrder::Result LiveOrder::next(std::uint32_t plant, Topic topic, const protocol::AttemptId& id,
                                  std::uint32_t index, std::uint64_t stamp,
                                  const std::array<double, 3>& values, protocol::Rejection& why) {
  Stream& s = streams_[key(plant, topic, id)];
  const auto i = static_cast<std::int64_t>(index);
  if (stamp != 0 && i == s.highest && stamp == s.stamp && values == s.values) {
    return Result::kRepeat;
  }
  if (i <= s.highest) {
    why = rejection(topicName(topic), "index", std::to_string(index),
                    "duplicate or out of order: index " + std::to_string(s.highest) + " of " +
                        protocol::toString(id) + " was received already");
    return Result::kRejected;
  }
  s.highest = i;
  s.stamp = stamp;
  s.values = values;
  ++s.count;
  return Result::kNext;
}

std::uint64_t LiveOrder::stored(std::uint32_t plant, Topic topic,
                                const protocol::AttemptId& id) const {
  const auto it = streams_.find(key(plant, topic, id));
  return it == streams_.end() ? 0 : it->second.count;
}

}  // namespace flexarm::recorder
