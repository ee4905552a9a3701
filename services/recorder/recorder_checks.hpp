#pragma once
// What the recorder refuses beyond protocol/record_checks.hpp (which checks one message
// alone): trials outside the run, attempts that cannot be, the controller's stale-timeout
// command, a malformed status, and live samples out of order. Each check returns the problem
// as a protocol::Rejection naming the topic, the field and the value, or nullopt.
//
// The bounds come from the run's configuration: trials 0 .. K (K = ilc.iterations, or the
// recorder's --iterations) with N samples, and the identification trial -1 with N_id
// samples. They bound what a stranger on the domain can make the recorder store.
#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <tuple>

#include "flexarm_idl/flexarm.h"
#include "protocol/rejection.hpp"
#include "protocol/trial_follower.hpp"

namespace flexarm::recorder {

struct TrialBounds {
  // The last trial >= 0: the trials are 0 .. iterations. K learning iterations, or 2K when
  // the law runs an adjoint trial after each learning trial (lastTrialNumber()).
  std::int32_t iterations = 0;
  std::uint32_t samples = 0;               // N of the learning trials
  std::uint32_t identification_samples = 0;  // N_id of trial -1; 0: trial -1 is refused

  // N of `trial`: N_id for the identification trial, N otherwise.
  std::uint32_t samplesOf(std::int32_t trial) const noexcept;
};

// trial in -1 .. K (-1 only with N_id > 0); the rejection names `field` (e.g. "iteration").
std::optional<protocol::Rejection> checkTrial(const TrialBounds& b, const char* topic,
                                              std::int32_t trial, const char* field = "trial");

// checkTrial, then attempt >= 1.
std::optional<protocol::Rejection> checkAttemptOf(const TrialBounds& b, const char* topic,
                                                  std::int32_t trial, std::uint32_t attempt);

// IlcInput.iteration in 0 .. K + 1 (the learner's input after the last trial is U(K+1)).
std::optional<protocol::Rejection> checkIteration(const TrialBounds& b, std::int32_t iteration);

// TrialState: trial -1 .. K (-1 also without N_id: an idle plant reports trial -1).
std::optional<protocol::Rejection> checkStateTrial(const TrialBounds& b, std::int32_t trial);

// ServiceStatus: a role of the enum, ready_trial in -1 .. K + 1.
std::optional<protocol::Rejection> checkStatus(const TrialBounds& b, const ilc::ServiceStatus& m);

// An ActuatorCommand with sensor_stamp_ns 0 is the controller's stale-timeout 0 V: it answers
// no sample, the plant does not apply it, and stored it would take the place of the real
// command of that index.
std::optional<protocol::Rejection> checkAnswersASample(const ilc::ActuatorCommand& m);

// The live loop streams, per plant, topic and attempt: each index must be above the last one
// stored. The last sample again, with the same non-zero stamp and the same values (a
// lockstep plant publishes a sample again when its command did not come, and the controller
// answers it again) is a repeat: not stored twice, not an error. Anything else at or below
// the last index is a duplicate or out of order. Not thread-safe.
class LiveOrder {
 public:
  enum class Topic { kSensor = 0, kCommand = 1, kArmEstimate = 2 };
  enum class Result { kNext, kRepeat, kRejected };

  // Whether the sample may be stored; on kNext it becomes the last of its stream. `stamp`:
  // the sample's (sensor_)stamp_ns, 0 for a stream without stamps (arm_estimate, whose
  // repeats are not told apart). On kRejected, `why` holds the rejection.
  Result next(std::uint32_t plant, Topic topic, const protocol::AttemptId& id,
              std::uint32_t index, std::uint64_t stamp, const std::array<double, 3>& values,
              protocol::Rejection& why);

  // Samples of the stream stored live (kNext).
  std::uint64_t stored(std::uint32_t plant, Topic topic, const protocol::AttemptId& id) const;

 private:
  struct Stream {
    std::int64_t highest = -1;  // the highest index stored
    std::uint64_t stamp = 0;    // its stamp
    std::array<double, 3> values{};
    std::uint64_t count = 0;
  };
  using Key = std::tuple<std::uint32_t, int, std::int32_t, std::uint32_t>;
  static Key key(std::uint32_t plant, Topic topic, const protocol::AttemptId& id) {
    return {plant, static_cast<int>(topic), id.trial, id.attempt};
  }
  std::map<Key, Stream> streams_;
};

}  // namespace flexarm::recorder
