#pragma once
// PlantCore: the plant's trial state machine (protocol steps 1, 3, 4), free of DDS and of any
// clock. The node loop feeds it decoded messages and the current CLOCK_MONOTONIC time and
// publishes what it returns.
//
//   IDLE --RESET k--> READY k --START k--> RUNNING k --sample N--> COMPLETED k
//                                              |-- timeout, ABORT/STOP k, RESET, DONE,
//                                              |   driver failure --> ABORTED k
//   RESET (k, a) of a newer attempt is accepted in any phase (a running trial is aborted
//   first). Every message carries the attempt a of TrialControl: TrialState, SensorSample
//   and PlantTrial are stamped with it, and a command is applied only when it carries it.
//   RESET or START of the attempt last started is ignored (late or duplicate; a repeat is a
//   new attempt), of an earlier attempt rejected as stale (TrialFollower).
//
// Trials k >= 0 have N = samples; the identification trial (kIdentificationTrial = -1, driven
// by flexarm-identifier before the experiment) has N = identification_samples, and is refused
// when that is 0.
//
// Within RUNNING the core alternates:
//   wantsSample():      the node calls nextSample(now) at sample instant t (publishes it);
//                       after sample N the trial is complete;
//   awaitingCommand():  the command for t is due; onCommand() validates what arrives.
//       Lockstep: an accepted command is written to the driver at once and the core moves to
//         sample t + 1; if none is accepted in time the node calls commandTimeout() (abort).
//       Realtime: an accepted command is held until the node calls applyPoint() at the apply
//         deadline; applyPoint() writes it, or, when none came, writes the previous command
//         again (0 V before the first) and counts a miss.
//
// Every call that can end a trial returns Publications: the PlantTrial record and the
// TrialState(s) to publish, in that order. The driver's stop() is called whenever a trial ends.
// Not thread-safe: one loop owns it. Its member functions do not throw (driver exceptions
// abort the trial and become its reason), except std::bad_alloc.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "flexarm_idl/flexarm.h"
#include "plant/plant_driver.hpp"
#include "protocol/rejection.hpp"
#include "protocol/trial_follower.hpp"

namespace flexarm::plant {

enum class ClockMode { Lockstep, Realtime };

/// "lockstep" or "realtime".
const char* clockModeName(ClockMode mode) noexcept;

struct PlantCoreSettings {
  std::uint32_t plant_id = 0;
  int samples = 0;  ///< N: trials have samples t = 0 .. N (> 0, <= ilc::kMaxTrialSamples - 1)
  ClockMode clock = ClockMode::Lockstep;
  /// N of the identification trial (same bounds as samples); 0: the plant refuses that trial.
  int identification_samples = 0;
  /// Realtime: this many missed commands in a row abort the trial, with 0 V applied at the
  /// last of them (the controller is gone, or too late to be trusted); 0: never.
  int max_missed_in_row = 0;
};

/// A dropped message, for StatusReporter::reject(topic, field, value, why).
using Rejection = protocol::Rejection;

/// What to publish after a call: `trial` on flexarm/plant_trial first, then `states` on
/// flexarm/trial_state in order.
struct Publications {
  std::optional<ilc::PlantTrial> trial;
  std::vector<ilc::TrialState> states;
  bool empty() const noexcept { return !trial && states.empty(); }
};

struct ControlResult {
  enum class Kind {
    kOtherPlant,      ///< for another plant: ignored, not an error
    kRejected,        ///< invalid or inapplicable (see rejection)
    kIgnored,         ///< valid but nothing to do (duplicate START, STOP with no trial running)
    kReset,           ///< reset for the trial: READY
    kStarted,         ///< trial running
    kEnded,           ///< ABORT/STOP ended the running trial
    kExperimentDone,  ///< EXPERIMENT_DONE: the service should exit
  };
  Kind kind = Kind::kIgnored;
  std::optional<Rejection> rejection;
  Publications out;
};

struct CommandResult {
  enum class Kind { kOtherPlant, kRejected, kAccepted };
  Kind kind = Kind::kRejected;
  std::optional<Rejection> rejection;
  Publications out;  ///< non-empty when writing the command ended the trial (driver failure)
};

struct SampleResult {
  std::optional<ilc::SensorSample> sample;  ///< empty when reading the driver failed
  Publications out;                         ///< non-empty when the trial ended
};

struct ApplyResult {
  bool missed = false;  ///< no command had arrived: the previous one was held
  double applied = 0.0;
  Publications out;
};

class PlantCore {
 public:
  /// `driver` must outlive the core. Throws std::invalid_argument when samples is out of range.
  PlantCore(const PlantCoreSettings& settings, PlantDriver& driver);

  /// TRIAL_RESET, TRIAL_START, TRIAL_STOP, TRIAL_ABORT, EXPERIMENT_DONE (see the file comment).
  /// RESET/START must carry samples == N, attempt >= 1 and a trial >= 0, or the
  /// identification trial with samples == identification_samples; (trial, attempt) below the
  /// current one is stale (rejected). START must name the attempt the plant is READY for;
  /// STOP/ABORT end the running trial only when they name its attempt.
  ControlResult onControl(const ilc::TrialControl& control, std::uint64_t now_ns);

  /// Precondition: wantsSample(). Reads the driver and returns SensorSample{P, k, t, now_ns,
  /// ...}; after t = N the trial is complete and `out` holds PlantTrial and TrialState.
  /// Without a running trial (precondition broken) returns an empty result.
  SampleResult nextSample(std::uint64_t now_ns);

  /// Validates a command: plant id (another: kOtherPlant), a trial running and this one, the
  /// index the core waits for, sensor_stamp_ns equal to the stamp of that sample (a command
  /// answers the sample it was computed from), finite u, u_fb and u_ilc. Lockstep: writes u to the driver and advances.
  /// Realtime: holds it for applyPoint(); a second command for the same index is rejected.
  CommandResult onCommand(const ilc::ActuatorCommand& command, std::uint64_t now_ns);

  /// Realtime only; precondition: awaitingCommand(). Writes the held command, or the previous
  /// one counting a miss, and moves to sample t + 1. The max_missed_in_row-th miss in a row
  /// writes 0 V instead and aborts the trial (`out` holds its record and state).
  ApplyResult applyPoint(std::uint64_t now_ns);

  /// Lockstep: no command for t arrived within `timeout_s`: aborts the trial.
  Publications commandTimeout(std::uint64_t now_ns, double timeout_s);

  /// Aborts the running trial with `reason` (e.g. a stop signal). Empty when none is running.
  Publications abort(const std::string& reason, std::uint64_t now_ns);

  bool running() const noexcept { return phase_ == ilc::PHASE_RUNNING; }
  bool wantsSample() const noexcept { return running() && !awaiting_; }
  bool awaitingCommand() const noexcept { return running() && awaiting_; }
  /// Realtime: a command for the current index has been accepted and waits for applyPoint().
  bool hasHeldCommand() const noexcept { return held_.has_value(); }
  bool experimentDone() const noexcept { return done_; }

  ilc::TrialPhase phase() const noexcept { return phase_; }
  std::int32_t trial() const noexcept { return trial_; }
  /// The attempt at trial() the plant is reset for or runs (0 before the first RESET).
  std::uint32_t attempt() const noexcept { return attempt_; }
  /// The sample index the trial is at (the next sample to take, or the command awaited).
  std::uint32_t index() const noexcept { return index_; }
  std::uint32_t missedCommands() const noexcept { return missed_; }
  /// stamp_ns of the last sample taken: the sensor_stamp_ns its command must carry.
  std::uint64_t sampleStamp() const noexcept { return sample_stamp_ns_; }
  /// N of the trial reset last (settings().samples before any).
  int trialSamples() const noexcept { return n_; }
  const PlantCoreSettings& settings() const noexcept { return settings_; }

 private:
  ilc::TrialState state(ilc::TrialPhase phase, std::uint32_t index) const;
  Publications endTrial(ilc::TrialOutcome outcome, const std::string& reason, std::uint64_t now_ns);
  Rejection reject(const std::string& topic, const std::string& field, const std::string& value,
                   const std::string& why) const;
  std::optional<Publications> write(double u, std::uint64_t now_ns);
  Rejection attemptRejection(const ilc::TrialControl& c, const std::string& why) const;

  PlantCoreSettings settings_;
  PlantDriver& driver_;
  ilc::TrialPhase phase_ = ilc::PHASE_IDLE;
  std::int32_t trial_ = -1;
  std::uint32_t attempt_ = 0;  ///< of trial_; 0 before the first RESET
  /// The attempts RESET has moved the plant to; RESET/START of an earlier one is stale.
  protocol::TrialFollower follower_{settings_.plant_id};
  std::optional<protocol::AttemptId> started_;  ///< the attempt START began last
  std::uint32_t index_ = 0;
  std::uint64_t sample_stamp_ns_ = 0;  ///< stamp_ns of sample index_ (the one awaiting its command)
  bool awaiting_ = false;
  bool done_ = false;
  std::uint32_t missed_ = 0;
  int missed_in_row_ = 0;
  int n_ = 0;  ///< N of the current trial
  double previous_u_ = 0.0;     ///< the last command written (realtime hold)
  std::optional<double> held_;  ///< realtime: accepted command for index_, not yet applied
  ilc::PlantTrial record_;
};

}  // namespace flexarm::plant
