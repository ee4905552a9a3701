#pragma once
// TrialFollower: where a message stands against the attempt a service follows for its plant.
//
// Every trial-scoped message carries (trial, attempt): the supervisor numbers the attempts at
// a trial 1, 2, ... (TrialControl.attempt), the plant stamps every sample, state and record of
// an attempt with it, and the other services copy it into what they derive. AttemptId orders
// them lexicographically, (trial, attempt) < (trial', attempt') when trial < trial' or
// trial == trial' and attempt < attempt'. The identification trial (trial -1) comes before
// every trial of the experiment.
//
// classify() of a message (plant, trial, attempt) against the followed attempt F:
//   kOtherPlant  plant is not the follower's
//   kInvalid     attempt == 0 (attempts start at 1)
//   kCurrent     (trial, attempt) == F
//   kStale       (trial, attempt) <  F: an earlier attempt or trial (replayed history after a
//                restart, a late message): counted, not an error
//   kAhead       trial > F.trial + max_ahead: further ahead than the caller may follow from
//                this message
//   kNewer       otherwise (trial, attempt) > F: a repeat (same trial, higher attempt; the
//                attempt may jump when repeats were missed) or a later trial
// Before anything is followed every valid message of the plant is kNewer (max_ahead is not
// applied: a service that starts late follows whatever it hears first).
//
// The follower only classifies and counts; the caller decides what a class means for it
// (e.g. the controller follows a newer attempt from a sample only at its sample 0) and calls
// follow(). Never throws; not thread-safe.
#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>

namespace flexarm::protocol {

struct AttemptId {
  std::int32_t trial = 0;
  std::uint32_t attempt = 1;

  friend bool operator==(const AttemptId& a, const AttemptId& b) noexcept {
    return a.trial == b.trial && a.attempt == b.attempt;
  }
  friend bool operator!=(const AttemptId& a, const AttemptId& b) noexcept { return !(a == b); }
  friend bool operator<(const AttemptId& a, const AttemptId& b) noexcept {
    return a.trial < b.trial || (a.trial == b.trial && a.attempt < b.attempt);
  }
  friend bool operator>(const AttemptId& a, const AttemptId& b) noexcept { return b < a; }
  friend bool operator<=(const AttemptId& a, const AttemptId& b) noexcept { return !(b < a); }
  friend bool operator>=(const AttemptId& a, const AttemptId& b) noexcept { return !(a < b); }
};

// "trial 3 attempt 2"
std::string toString(const AttemptId& id);

enum class Follow { kCurrent, kNewer, kStale, kAhead, kOtherPlant, kInvalid };
inline constexpr std::size_t kFollowClasses = 6;

// "current", "newer", "stale", "ahead", "other plant", "invalid"
const char* toString(Follow f) noexcept;

class TrialFollower {
 public:
  static constexpr std::int32_t kUnbounded = std::numeric_limits<std::int32_t>::max();

  // max_ahead >= 0: how many trials beyond the followed one a message may be and still be
  // kNewer (kUnbounded: any). A negative max_ahead is taken as 0.
  explicit TrialFollower(std::uint32_t plant_id, std::int32_t max_ahead = kUnbounded) noexcept;

  // The class of a message, without counting it.
  Follow classify(std::uint32_t plant_id, std::int32_t trial, std::uint32_t attempt) const noexcept;

  // classify() and count the result (counts()).
  Follow observe(std::uint32_t plant_id, std::int32_t trial, std::uint32_t attempt) noexcept;

  // From now on `id` is the followed attempt (the caller has checked it is newer).
  void follow(const AttemptId& id) noexcept { current_ = id; }

  const std::optional<AttemptId>& current() const noexcept { return current_; }
  std::uint32_t plantId() const noexcept { return plant_id_; }

  // Messages observed per class (index: static_cast<std::size_t>(Follow)).
  std::uint64_t count(Follow f) const noexcept { return counts_[static_cast<std::size_t>(f)]; }
  // "12 current, 1 newer, 32 stale" (classes with a zero count left out); "" when none.
  std::string summary() const;

 private:
  std::uint32_t plant_id_;
  std::int32_t max_ahead_;
  std::optional<AttemptId> current_;
  std::array<std::uint64_t, kFollowClasses> counts_{};
};

}  // namespace flexarm::protocol
