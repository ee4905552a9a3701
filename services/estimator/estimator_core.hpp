#pragma once
// EstimatorCore: the arm-angle estimator of protocol step 6 without DDS. It takes decoded
// SensorSample / PlantTrial / TrialControl messages and returns what to publish.
//
// Live: every sample of the attempt followed goes through the configured ArmAngleEstimator
// (makeArmAngleEstimator(cfg.estimator.kind, estimatorParams(cfg))), reset when a newer
// attempt begins (its RESET or START, or its first sample when that comes first:
// protocol::TrialFollower, the attempt number decides), and gives an ArmAngleEstimate of the
// same (trial, attempt).
// The core records which indices 0 .. N it received.
//
// Per attempt: on PlantTrial{COMPLETED} of the attempt followed the whole record is run through a
// second, freshly reset estimator of the same kind, so the EstimateTrial does not depend on
// what the best-effort loop lost; `missing` lists the indices never received live. When no
// sample was lost the live estimates and the recomputed ones are the same numbers (same code
// on the same inputs from the same state). After a lost sample the live estimates of dynamic
// estimators (kalman, model) are approximate: the estimator steps over the gap.
//
// ready_trial is the trial the core has reset for: 0 at start-up, k after RESET k.
//
// Not thread-safe; one loop owns it.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "config/experiment_config.hpp"
#include "estimation/arm_angle_estimator.hpp"
#include "flexarm_idl/flexarm.h"
#include "protocol/rejection.hpp"
#include "protocol/trial_follower.hpp"

namespace flexarm::estimator {

// What became of the last message handed to the core.
enum class Disposition {
  kUsed,      // valid and acted on (it may still produce nothing, e.g. an aborted trial)
  kIgnored,   // for another plant or of a trial < 0 (identification), or the sample used last
              // received again (a lockstep re-send): counted, not an error
  kRejected,  // malformed or inconsistent: see lastRejection()
};

// Why a message was dropped, in the terms StatusReporter::reject logs: "field = value: why"
// (topic left empty: the node knows it).
using Rejection = protocol::Rejection;

class EstimatorCore {
 public:
  // N = cfg.trialSamples(). Throws std::invalid_argument (unknown kind, invalid parameters)
  // or std::runtime_error as makeArmAngleEstimator does.
  EstimatorCore(const ExperimentConfig& cfg, std::uint32_t plant_id);

  // A live sample: its estimate, or nullopt for another plant or a trial < 0 (kIgnored: the
  // identification trial, kIdentificationTrial, is not the estimator's), an earlier
  // attempt's sample (kIgnored, stale), or a rejection (kRejected): what
  // protocol::checkSensorSample refuses, a trial more than one beyond the one followed, an
  // index at or below one already received in the attempt (duplicate, out of order). Throws std::bad_alloc at most (only to describe a rejection).
  std::optional<ilc::ArmAngleEstimate> onSensor(const ilc::SensorSample& sample);

  // The EstimateTrial (same trial and attempt) for a COMPLETED PlantTrial of the attempt
  // followed: estimator kind, theta_a_hat[N+1] recomputed over the record, missing = indices
  // never received live. nullopt for an ABORTED trial (kUsed), another plant, a trial < 0 or
  // another attempt than the one followed (kIgnored: an earlier one's record is stale), or a
  // rejection: what protocol::checkPlantTrial refuses, an attempt already answered. Throws std::bad_alloc at most.
  std::optional<ilc::EstimateTrial> onPlantTrial(const ilc::PlantTrial& record);

  // TRIAL_RESET / TRIAL_START (k, a) of a newer attempt: resets for it (ready_trial = k); of
  // the attempt followed: nothing. EXPERIMENT_DONE: experimentDone() becomes true.
  // TRIAL_STOP and TRIAL_ABORT change nothing (the plant's aborted PlantTrial follows).
  // Ignored (kIgnored): trial < 0, an earlier attempt (stale). Rejected: what
  // protocol::checkTrialControl refuses (samples != N, attempt 0, an unknown command).
  // Throws std::bad_alloc at most.
  Disposition onControl(const ilc::TrialControl& control);

  // The trial the core has reset for (0 at start-up). Never throws.
  std::int32_t readyTrial() const noexcept { return trial_; }
  bool experimentDone() const noexcept { return done_; }

  Disposition lastDisposition() const noexcept { return last_; }
  // Meaningful when lastDisposition() is kRejected.
  const Rejection& lastRejection() const noexcept { return rejection_; }
  std::uint64_t ignoredCount() const noexcept { return ignored_; }

  // Indices of the current trial received live so far. Never throws.
  std::uint32_t receivedCount() const noexcept { return received_count_; }
  std::uint32_t trialSamples() const noexcept { return n_; }
  const std::string& kind() const noexcept { return kind_; }
  // The attempt followed (0 before any) and the messages per class of attempt.
  std::uint32_t currentAttempt() const noexcept { return attempt_; }
  const protocol::TrialFollower& follower() const noexcept { return follower_; }

 private:
  void resetFor(std::int32_t trial, std::uint32_t attempt) noexcept;
  void ignore() noexcept;
  void reject(std::string field, std::string value, std::string why);

  std::uint32_t plant_id_;
  std::uint32_t n_;
  std::unique_ptr<ArmAngleEstimator> live_;
  std::unique_ptr<ArmAngleEstimator> batch_;
  std::string kind_;

  std::int32_t trial_ = 0;
  std::uint32_t attempt_ = 0;
  // Samples may move it on by one trial (a newer attempt's sample), controls by any.
  protocol::TrialFollower follower_{plant_id_, 1};
  std::vector<char> received_;  // N + 1 flags for the current trial
  std::uint32_t received_count_ = 0;
  std::int64_t last_index_ = -1;  // highest index received in the current trial
  bool answered_ = false;         // EstimateTrial published since the last reset
  std::optional<ilc::SensorSample> last_sample_;  // the sample used last
  bool done_ = false;

  Disposition last_ = Disposition::kUsed;
  Rejection rejection_;
  std::uint64_t ignored_ = 0;
};

}  // namespace flexarm::estimator
