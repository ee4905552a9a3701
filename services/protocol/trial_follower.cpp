#include "protocol/trial_follower.hpp"

namespace flexarm::protocol {

std::string toString(const AttemptId& id) {
  return "trial " + std::to_string(id.trial) + " attempt " + std::to_string(id.attempt);
}

const char* toString(Follow f) noexcept {
  switch (f) {
    case Follow::kCurrent:
      return "current";
    case Follow::kNewer:
      return "newer";
    case Follow::kStale:
      return "stale";
    case Follow::kAhead:
      return "ahead";
    case Follow::kOtherPlant:
      return "other plant";
    case Follow::kInvalid:
      return "invalid";
  }
  return "?";
}

TrialFollower::TrialFollower(std::uint32_t plant_id, std::int32_t max_ahead) noexcept
    : plant_id_(plant_id), max_ahead_(max_ahead < 0 ? 0 : max_ahead) {}

Follow TrialFollower::classify(std::uint32_t plant_id, std::int32_t trial,
                               std::uint32_t attempt) const noexcept {
  if (plant_id != plant_id_) return Follow::kOtherPlant;
  if (attempt == 0) return Follow::kInvalid;
  if (!current_) return Follow::kNewer;
  const AttemptId id{trial, attempt};
  if (id == *current_) return Follow::kCurrent;
  if (id < *current_) return Follow::kStale;
  // trial > current + max_ahead, computed without overflow. kUnbounded admits any trial: the
  // distance from a negative current trial to a large one exceeds INT32_MAX.
  if (max_ahead_ != kUnbounded && trial > current_->trial &&
      static_cast<std::int64_t>(trial) - current_->trial > static_cast<std::int64_t>(max_ahead_))
    return Follow::kAhead;
  return Follow::kNewer;
}

Follow TrialFollower::observe(std::uint32_t plant_id, std::int32_t trial,
                              std::uint32_t attempt) noexcept {
  const Follow f = classify(plant_id, trial, attempt);
  ++counts_[static_cast<std::size_t>(f)];
  return f;
}

std::string TrialFollower::summary() const {
  std::string out;
  for (std::size_t i = 0; i < kFollowClasses; ++i) {
    if (counts_[i] == 0) continue;
    if (!out.empty()) out += ", ";
    out += std::to_string(counts_[i]) + " " + toString(static_cast<Follow>(i));
  }
  return out;
}

}  // namespace flexarm::protocol
