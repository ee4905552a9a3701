#pragma once
// EstimatorCore: the arm-angle estimator of protocol step 6 without DDS. It takes decoded
// SensorSample / PlantTrial / TrialControl messages and returns what to publish.
//
// Live: every sample of the current trial goes through the configured ArmAngleEstimator
// (makeArmAngleEstimator(cfg.estimator.kind, estimatorParams(cfg))), reset when the trial is
// reset (RESET k, or the first sample of trial current + 1), and gives an ArmAngleEstimate.
// The core records which indices 0 .. N it received.
//
// Per trial: on PlantTrial{COMPLETED} for the current trial the whole record is run through a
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

namespace flexarm::estimator {

// What became of the last message handed to the core.
enum class Disposition {
  kUsed,      // valid and acted on (it may still produce nothing, e.g. an aborted trial)
  kIgnored,   // for another plant or of a trial < 0 (identification), or the sample used last
              // received again (a lockstep re-send): counted, not an error
  kRejected,  // malformed or inconsistent: see lastRejection()
};

// Why a message was dropped, in the terms StatusReporter::reject logs: "field = value: why".
struct Rejection {
  std::string field;  // e.g. "arm_acc", "theta_m[17]", "theta_m.size()"
  std::string value;  // the offending value as text
  std::string why;
};

class EstimatorCore {
 public:
  // N = cfg.trialSamples(). Throws std::invalid_argument (unknown kind, invalid parameters)
  // or std::runtime_error as makeArmAngleEstimator does.
  EstimatorCore(const ExperimentConfig& cfg, std::uint32_t plant_id);

  // A live sample: its estimate, or nullopt for another plant or a trial < 0 (kIgnored: the
  // identification trial, kIdentificationTrial, is not the estimator's) or a rejection
  // (kRejected): theta_m, arm_acc or theta_a_encoder not finite, index > N, a trial other than
  // the current or next one, an index at or below one already received (duplicate, out of
  // order). Throws std::bad_alloc at most (only to describe a rejection).
  std::optional<ilc::ArmAngleEstimate> onSensor(const ilc::SensorSample& sample);

  // The EstimateTrial for a COMPLETED PlantTrial of the current trial: estimator kind,
  // theta_a_hat[N+1] recomputed over the record, missing = indices never received live.
  // nullopt for an ABORTED trial (kUsed), another plant or a trial < 0 (kIgnored), or a
  // rejection: a trial
  // other than the current one, a trial already answered since its reset, an unknown outcome,
  // theta_m / arm_acc / theta_a_encoder not of size N+1, u not of size N, or a value that is
  // not finite (named with its index). Throws std::bad_alloc at most.
  std::optional<ilc::EstimateTrial> onPlantTrial(const ilc::PlantTrial& record);

  // TRIAL_RESET k: resets for trial k (ready_trial = k). TRIAL_START k: the same unless the
  // core is reset for k and k has not ended (sample N or its EstimateTrial). EXPERIMENT_DONE:
  // experimentDone() becomes true. TRIAL_STOP and TRIAL_ABORT change nothing (the plant's aborted
  // PlantTrial follows). Ignored (kIgnored): trial < 0. Rejected: samples != N (RESET, START),
  // RESET or START of a
  // trial below the current one (stale: trials only move forward), an unknown command.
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

 private:
  void resetFor(std::int32_t trial) noexcept;
  void ignore() noexcept;
  void reject(std::string field, std::string value, std::string why);
  bool checkRecord(const std::vector<double>& v, const char* name);

  std::uint32_t plant_id_;
  std::uint32_t n_;
  std::unique_ptr<ArmAngleEstimator> live_;
  std::unique_ptr<ArmAngleEstimator> batch_;
  std::string kind_;

  std::int32_t trial_ = 0;
  std::vector<char> received_;  // N + 1 flags for the current trial
  std::uint32_t received_count_ = 0;
  std::int64_t last_index_ = -1;  // highest index received in the current trial
  bool answered_ = false;         // EstimateTrial published since the last reset
  std::uint64_t last_stamp_ = 0;  // the newest stamp_ns of a sample used, over all trials
  std::optional<ilc::SensorSample> last_sample_;  // the sample used last
  bool done_ = false;

  Disposition last_ = Disposition::kUsed;
  Rejection rejection_;
  std::uint64_t ignored_ = 0;
};

}  // namespace flexarm::estimator
