#pragma once
// SupervisorCore: sequences the experiment for one plant (DDS-free).
//
//   wait until plant, controller, estimator, learner and recorder report status
//   for k = 0 .. K:  RESET (k, a) -> plant READY (k, a), controller and estimator follow
//                    (k, a) and are ready for k -> START (k, a)
//                    -> PlantTrial k (aborted: repeat) -> EstimateTrial k (progress line)
//                    -> controller holds U(k+1) (else the learner refused: repeat trial k)
//                       and the recorder has stored trial k (at most record_timeout)
//   recorder has written trial K -> EXPERIMENT_DONE
// A trial is repeated at most `max_repeats` times; a step that waits longer than its timeout
// repeats the trial (or fails the run when nothing can be repeated).
// Faults: while a needed service sends no status for liveliness_timeout it is away and the
// supervisor holds (no timeout runs out); a plant that comes back restarted (its ready_trial
// went back) while a trial is reset or runs, or a controller while it runs, has lost the trial
// under way, which is then repeated. START waits until the controller and the estimator report
// (ServiceStatus.followed_trial / followed_attempt) that they follow the attempt being reset:
// the last status of a process that died (it held the input, it was ready) says nothing of
// the process restarted in its place, which must take the RESET and get its input again. The
// RESET is sent again every reset_resend until the plant is READY and both follow it.
// Purposes: the learner's IlcInput for trial k + 1 says what that trial is for (a learning
// trial of iteration i + 1, or, when the law runs adjoint trials, the adjoint trial of
// iteration i); the supervisor starts trial k + 1 with that purpose (TrialControl.purpose,
// .iteration) once the request has come and matches the sequence: with
// settings.adjoint_trials the adjoint trial of iteration i after its learning trial, then the
// learning trial of i + 1; without, the learning trial of i + 1 alone (not waited for). The
// experiment ends with the learning trial of iteration K: trial K, or 2K with adjoint trials.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "flexarm_idl/flexarm.h"
#include "protocol/rejection.hpp"
#include "protocol/trial_follower.hpp"

namespace flexarm::supervisor {

struct SupervisorSettings {
  std::uint32_t plant_id = 0;
  int iterations = 20;  ///< K: learning iterations 0 .. K
  /// The law runs an adjoint trial after each learning trial (ilc.law: model_free): trials
  /// 0 .. 2K, learning iteration i in trial 2i, its adjoint trial 2i + 1.
  bool adjoint_trials = false;
  int samples = 375;          ///< N
  int max_repeats = 3;        ///< per trial
  double ready_timeout = 30.0;   ///< [s] services up, plant READY, inputs arrived
  double trial_timeout = 120.0;  ///< [s] from START to PlantTrial
  double record_timeout = 15.0;  ///< [s] EstimateTrial, next input, recorder row
  /// [s] from "all services up" to RESET 0 (>= 0): time for participants that joined with
  /// the services (a monitor, a second recorder) to finish discovery; a lost discovery
  /// message is repaired at Fast DDS's 3 s heartbeat.
  double start_delay = 0.0;
  /// [s] a needed service whose status (sent about once a second) has not arrived for this
  /// long is away: the supervisor holds (its timeouts wait) until it is back.
  double liveliness_timeout = 3.0;
  /// [s] RESET k is sent again this often until the plant reports READY k.
  double reset_resend = 1.0;
};

/// A dropped message, for StatusReporter::reject(topic, field, value, why).
using Rejection = protocol::Rejection;

struct TrialProgress {
  int trial = 0;
  ilc::TrialPurpose purpose = ilc::TRIAL_LEARNING;
  int iteration = 0;  ///< the learning iteration the trial belongs to
  int attempt = 1;  ///< the attempt whose records gave these numbers (1: the first)
  double max_error_encoder = 0.0;
  double max_error_estimate = 0.0;
  double ratio = 0.0;  ///< max_error_encoder / trial 0's
};

class SupervisorCore {
 public:
  /// `reference`: r(0) .. r(N). Throws std::invalid_argument when its size is not N + 1.
  SupervisorCore(const SupervisorSettings& settings, Eigen::VectorXd reference);

  /// Each takes a message of its topic; another plant's is ignored (nullopt), and so are
  /// TrialState, PlantTrial and EstimateTrial of a trial < 0 (the identification trial,
  /// kIdentificationTrial, which flexarm-identifier drives before the experiment). A malformed
  /// one is dropped and described (nothing the core holds changes): ServiceStatus with an
  /// unknown role or ready_trial outside -1 .. K + 1; TrialState, PlantTrial, EstimateTrial
  /// as protocol::checkTrialState / checkPlantTrial / checkEstimateTrial refuse them. Of the
  /// well-formed ones only those of the attempt under way (trial, wire attempt) count; those of
  /// an earlier attempt are stale (ignored, counted by staleCount()), those of a later one are
  /// rejected (no plant runs an attempt this supervisor has not numbered).
  /// A service's status received at `now` (the clock of step(); < 0: not tracked, as in
  /// tests that do not exercise liveness). A plant or controller whose ready_trial goes back
  /// (a restarted process reports -1) marks the current trial for a repeat.
  std::optional<Rejection> onStatus(const ilc::ServiceStatus& s, double now = -1.0);
  std::optional<Rejection> onTrialState(const ilc::TrialState& s);
  std::optional<Rejection> onPlantTrial(const ilc::PlantTrial& t);
  std::optional<Rejection> onEstimateTrial(const ilc::EstimateTrial& t);
  /// The learner's input for a trial, read for its purpose (the request): one that
  /// protocol::checkPurpose refuses, for a trial outside 0 .. lastTrial() + 1, or an adjoint
  /// trial without settings.adjoint_trials is rejected.
  std::optional<Rejection> onIlcInput(const ilc::IlcInput& in);
  /// The number of the last trial: K, or 2K with adjoint trials.
  int lastTrial() const noexcept {
    return settings_.adjoint_trials ? 2 * settings_.iterations : settings_.iterations;
  }

  struct Action {
    std::optional<ilc::TrialControl> control;  ///< to publish
    std::vector<std::string> log;              ///< progress and warnings, one line each
    std::optional<TrialProgress> progress;     ///< a trial has finished
  };
  /// Advances the state machine; `now` is monotonic time in seconds.
  Action step(double now);

  bool done() const noexcept { return state_ == State::kDone; }
  bool failed() const noexcept { return state_ == State::kFailed; }
  const std::string& failure() const noexcept { return failure_; }
  const std::vector<TrialProgress>& trials() const noexcept { return finished_; }
  int repeats() const noexcept { return repeats_total_; }
  /// Trial states and records of earlier attempts received (late, or replayed history).
  std::uint64_t staleCount() const noexcept { return stale_; }

 private:
  enum class State { kWaitServices, kResetting, kRunning, kFinishing, kWaitInput, kWaitRecorder,
                     kDone, kFailed };
  ilc::TrialControl control(ilc::TrialCommandKind kind) const;
  void enter(State s, double now);
  void repeatOrFail(Action& a, double now, const std::string& why);
  std::int32_t ready(ilc::ServiceRole role) const;
  /// Whether `role`'s last status says it follows `id`.
  bool follows(ilc::ServiceRole role, const protocol::AttemptId& id) const;
  /// The attempt on the wire: 1 for the first of a trial, + 1 per repeat.
  std::uint32_t wireAttempt() const noexcept { return static_cast<std::uint32_t>(attempt_) + 1; }
  /// nullopt when (trial, attempt) is the attempt under way, or an earlier one (`stale` set,
  /// counted); a rejection when it is ahead of it (attempts are this supervisor's to number).
  std::optional<Rejection> currentAttempt(const char* topic, std::int32_t trial,
                                          std::uint32_t attempt, bool& stale);

  SupervisorSettings settings_;
  Eigen::VectorXd reference_;
  State state_ = State::kWaitServices;
  double entered_ = -1.0;
  std::optional<double> services_up_at_;  ///< when every needed service was first up
  std::map<int, double> last_seen_;       ///< role -> when its last status arrived
  std::optional<std::string> restarted_;  ///< a loop service restarted during this trial
  bool holding_ = false;                  ///< a needed service is silent: timeouts wait
  double last_reset_ = 0.0;               ///< when RESET of the current trial was last sent
  int trial_ = 0;
  int attempt_ = 0;  ///< repeats of the current trial so far (its wire attempt is + 1)
  std::uint64_t stale_ = 0;
  int repeats_total_ = 0;
  std::string failure_;
  std::map<int, std::int32_t> ready_;  // role -> ready_trial
  std::map<int, protocol::AttemptId> followed_;  // role -> the attempt it follows
  std::optional<ilc::TrialState> plant_state_;
  std::optional<ilc::PlantTrial> plant_trial_;
  std::optional<ilc::EstimateTrial> estimate_trial_;
  std::optional<double> trial0_error_;
  ilc::TrialPurpose purpose_ = ilc::TRIAL_LEARNING;  ///< of trial_
  int iteration_ = 0;                                ///< the learning iteration of trial_
  struct Request {
    ilc::TrialPurpose purpose = ilc::TRIAL_LEARNING;
    int iteration = 0;
  };
  std::map<int, Request> requests_;  ///< trial -> the learner's request for it
  bool mismatch_logged_ = false;     ///< a request out of sequence was logged
  std::vector<TrialProgress> finished_;
};

}  // namespace flexarm::supervisor
