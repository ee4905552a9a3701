#pragma once
// ControllerCore: the controller of protocol step 5 without DDS. It takes decoded
// SensorSample / IlcInput / TrialControl messages and returns the ActuatorCommand to publish.
//
// Per sample t < N of the running trial k:
//   u_fb(t) = LQG step(theta_m(t), ref(t), u_k(t))      LqgController, designLqg(model, T, lqg)
//   u(t)    = clamp(u_fb(t) + u_k(t), -u_max, u_max)     cfg.controller.u_max
//   u(t)    = clamp(u(t), u(t-1) - du_max, u(t-1) + du_max)  cfg.controller.du_max, u(-1) = 0
// (the rate limit applies last, so |u| <= u_max holds whenever |u(t-1)| <= u_max).
// with ref = sampleSCurve(cfg.reference, T).angle and u_k the IlcInput held for iteration k
// (zeros when none is held when the trial begins).
//
// Attempts (protocol::TrialFollower): every message names (trial, attempt). RESET or START of
// a newer attempt resets the observer for it; so does the sample 0 of a newer attempt (of the
// same trial, or of the next one) when it comes before its RESET (control and samples are
// different topics): the attempt number decides, not the order of arrival nor any stamp.
// RESET/START of the attempt followed now change nothing; messages of an earlier attempt are
// stale (ignored, counted). An attempt whose first sample here is not sample 0 is not answered
// (a controller restarted while it ran: the observer has not seen its start); a lockstep
// plant sends an unanswered sample 0 again. Within an attempt an index below the next
// expected one (duplicate, out of order) is rejected. An index above it means samples were lost on
// the way: the observer is advanced through the missing samples with its own prediction (zero
// innovation,
//   xhat(j+1) = Ad xhat(j) + Bd u_fb(j)  [+ Bd u_k(j) if the observer sees the ILC])
// and then the sample is answered. Sample N ends the trial and is not answered. The sample
// answered last, received again unchanged (a lockstep plant that got no command for it
// publishes it again), gets the same command again, without a new LQG step.
//
// Not thread-safe; one loop owns it. Answering a sample (onSensor, staleCommand) does not
// allocate; a rejection does (it builds its message).
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "config/experiment_config.hpp"
#include "control/lqg.hpp"
#include "flexarm_idl/flexarm.h"
#include "protocol/rejection.hpp"
#include "protocol/trial_follower.hpp"

namespace flexarm::controller {

// What became of the last message handed to the core.
enum class Disposition {
  kUsed,      // valid and acted on (it may still produce nothing, e.g. sample N)
  kIgnored,   // for another plant: counted, not an error
  kRejected,  // malformed or inconsistent: see lastRejection()
};

// Why a message was dropped, in the terms StatusReporter::reject logs: "field = value: why"
// (topic left empty: the node knows it).
using Rejection = protocol::Rejection;

// One trial as the controller saw it; available once its sample N arrived.
struct TrialSummary {
  std::int32_t trial = -1;
  std::uint32_t attempt = 0;
  std::uint32_t answered = 0;        // commands produced from samples
  std::uint32_t lost = 0;            // samples 0 .. N never received (coasted over or skipped)
  std::uint32_t clamped = 0;         // commands where |u_fb + u_ilc| > u_max
  std::uint32_t rate_limited = 0;    // commands where |u - u(t-1)| would have exceeded du_max
  std::uint32_t answered_again = 0;  // samples that came again (lockstep re-send): same command
  bool zero_input = false;           // ran with zeros because no IlcInput was held
};

class ControllerCore {
 public:
  // How far ahead of the known trial an input is held (the depth of the trial records'
  // history, trial_record_writer in deploy/profiles/flexarm.xml).
  static constexpr std::int32_t kInputsAhead = 32;

  // Designs the LQG (designLqg(cfg.model, cfg.sample_time, cfg.lqg)) and samples the
  // reference for N = cfg.trialSamples(). cfg.controller.stale_timeout <= 0 switches the stale
  // command off. Throws what designLqg and sampleSCurve throw (std::invalid_argument,
  // std::runtime_error).
  ControllerCore(const ExperimentConfig& cfg, std::uint32_t plant_id);

  // A sensor sample received at `received_ns` (CLOCK_MONOTONIC, the node's clock). Returns the
  // command answering it, or nullopt: for t = N (Disposition kUsed), another plant or a trial
  // < 0 (kIgnored: the identification trial is driven by flexarm-identifier), an earlier
  // attempt's sample (kIgnored, stale), or a rejection (kRejected): what
  // protocol::checkSensorSample refuses (a non-finite channel, index > N, attempt 0), a
  // newer attempt's sample other than its sample 0, a trial more than one beyond the one
  // followed, an attempt stopped by the supervisor, an index already passed.
  // Allocates only to describe a rejection; throws std::bad_alloc at most.
  std::optional<ilc::ActuatorCommand> onSensor(const ilc::SensorSample& sample,
                                               std::uint64_t received_ns);

  // Stores the feed-forward input for input.iteration (the newest per iteration wins; an input
  // for the trial that is running takes effect from the trial's next run). An input may come
  // before the trial control of its trial: the two are separate topics, and a controller that
  // starts late receives both histories (up to 32 records each) in no fixed order. So inputs
  // up to kInputsAhead iterations beyond the known trial are held; at most kInputsAhead + 1
  // inputs are held in all (the lowest iterations go first). Rejected, keeping what was
  // held: what protocol::checkIlcInput refuses (iteration < 0, |sample_time - T| > 1e-12,
  // u.size() != N, a u value that is not finite or exceeds u_max), and once a trial k is
  // known an iteration > k + kInputsAhead. Once a trial k is known an iteration < k is stale
  // (kIgnored, counted by staleInputs(): history replayed after a restart). Throws
  // std::bad_alloc at most.
  Disposition onIlcInput(const ilc::IlcInput& input);

  // TRIAL_RESET / TRIAL_START (k, a) of a newer attempt: resets the observer and expects it
  // from t = 0; of the attempt followed now: nothing. TRIAL_STOP / TRIAL_ABORT (k, a): that
  // attempt ends (its later samples are rejected, no stale command). EXPERIMENT_DONE: as STOP,
  // and experimentDone() becomes true. Ignored (kIgnored): trial < 0, an earlier attempt
  // (stale: replayed history, a late control). Rejected: what protocol::checkTrialControl
  // refuses (samples != N for RESET/START, attempt 0, an unknown command). Throws
  // std::bad_alloc at most.
  Disposition onControl(const ilc::TrialControl& control);

  // The 0 V command {u = u_fb = u_ilc = 0, sensor_stamp_ns = 0} for the next index, once per
  // gap, when a trial is running, a command is still due (next index < N), and no sample has
  // been received for longer than the stale timeout before `now_ns`. Never throws.
  std::optional<ilc::ActuatorCommand> staleCommand(std::uint64_t now_ns) noexcept;

  // When staleCommand() will next produce a command if no sample arrives (CLOCK_MONOTONIC ns);
  // nullopt when it will not. Never throws.
  std::optional<std::uint64_t> staleDeadline() const noexcept;

  // The highest iteration an input is held for, and once a trial k is known at most k + 1
  // (the supervisor reads it as "holds the input of the next trial"); -1 when none. Never
  // throws.
  std::int32_t readyTrial() const noexcept;

  // Once per trial that began without an IlcInput: its number (then nullopt until the next
  // such trial). Never throws.
  std::optional<std::int32_t> takeTrialWithoutInput() noexcept;

  // Once per trial whose sample N arrived: what happened in it. Never throws.
  std::optional<TrialSummary> takeFinishedTrial() noexcept;

  bool experimentDone() const noexcept { return done_; }

  Disposition lastDisposition() const noexcept { return last_; }
  // Meaningful when lastDisposition() is kRejected.
  const Rejection& lastRejection() const noexcept { return rejection_; }

  // Messages ignored since construction: for another plant, of a trial < 0 (the
  // identification trial, which another service drives), of an earlier attempt (stale).
  std::uint64_t ignoredCount() const noexcept { return ignored_; }

  std::int32_t currentTrial() const noexcept { return trial_; }
  // The attempt at currentTrial() followed (0 before any).
  std::uint32_t currentAttempt() const noexcept { return attempt_; }
  // Inputs of iterations before the current trial received (stale, not an error).
  std::uint64_t staleInputs() const noexcept { return stale_inputs_; }
  // Messages per class of attempt (stale: earlier attempts' controls and samples).
  const protocol::TrialFollower& follower() const noexcept { return follower_; }
  // The sample index the core expects next in the current trial.
  std::uint32_t nextIndex() const noexcept { return next_; }
  std::uint32_t trialSamples() const noexcept { return n_; }
  const LqgController& lqg() const noexcept { return lqg_; }

 private:
  enum class Phase {
    kIdle,      // reset for trial_, no sample yet
    kRunning,   // samples 0 .. next_-1 seen, next_ <= N
    kFinished,  // sample N seen
    kStopped,   // STOP/ABORT/EXPERIMENT_DONE
  };

  void resetFor(std::int32_t trial, std::uint32_t attempt) noexcept;
  void begin() noexcept;
  ilc::ActuatorCommand answer(const ilc::SensorSample& sample) noexcept;
  void ignore() noexcept;
  void reject(std::string field, std::string value, std::string why);

  std::uint32_t plant_id_;
  std::uint32_t n_;
  double sample_time_;
  double u_max_;
  double du_max_;
  double ilc_max_;  // the feed-forward limit of IlcInput (controller.ilc_max)
  const char* ilc_max_key_;
  std::uint64_t stale_ns_;  // 0: no stale command
  LqgController lqg_;
  Eigen::VectorXd ref_;  // N + 1

  std::map<std::int32_t, std::vector<double>> inputs_;  // iteration -> u (N values)
  std::vector<double> active_u_;                        // the running trial's u (N values)

  std::int32_t trial_ = -1;
  std::uint32_t attempt_ = 0;
  // Samples may move it on by one trial (a newer attempt's sample 0), controls by any.
  protocol::TrialFollower follower_{plant_id_, 1};
  Phase phase_ = Phase::kIdle;
  std::uint32_t next_ = 0;
  double last_u_ = 0.0;  // the command answered last in this trial (0 before the first)
  std::optional<ilc::SensorSample> last_sample_;      // the sample answered last, this trial
  std::optional<ilc::ActuatorCommand> last_command_;  // and its answer
  std::uint64_t last_rx_ns_ = 0;
  bool stale_sent_ = false;
  bool done_ = false;

  TrialSummary summary_;
  bool summary_ready_ = false;
  bool without_input_notice_ = false;

  Disposition last_ = Disposition::kUsed;
  Rejection rejection_;
  std::uint64_t ignored_ = 0;
  std::uint64_t stale_inputs_ = 0;
};

}  // namespace flexarm::controller
