#pragma once
// SupervisorCore: sequences the experiment for one plant (DDS-free).
//
//   wait until plant, controller, estimator, learner and recorder report status
//   for k = 0 .. K:  RESET k -> plant READY k, controller and estimator ready for k -> START k
//                    -> PlantTrial k (aborted: repeat) -> EstimateTrial k (progress line)
//                    -> controller holds U(k+1) (else the learner refused: repeat trial k)
//   recorder has written trial K -> EXPERIMENT_DONE
// A trial is repeated at most `max_repeats` times; a step that waits longer than its timeout
// repeats the trial (or fails the run when nothing can be repeated).
// Faults: while a needed service sends no status for liveliness_timeout it is away and the
// supervisor holds (no timeout runs out); a plant that comes back restarted (its ready_trial
// went back) while a trial is reset or runs, or a controller while it runs, has lost the trial
// under way, which is then repeated (a controller restarted before START only delays it: START
// waits for its ready_trial). A trial the plant aborted (e.g. no command: the controller may
// be dead) is started again only after a controller status newer than the abort.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "flexarm_idl/flexarm.h"

namespace flexarm::supervisor {

struct SupervisorSettings {
  std::uint32_t plant_id = 0;
  int iterations = 20;        ///< K: trials 0 .. K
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
struct Rejection {
  std::string topic;
  std::string field;
  std::string value;
  std::string why;
};

struct TrialProgress {
  int trial = 0;
  int attempt = 0;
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
  /// kIdentificationTrial, which flexarm-identifier drives before the experiment). A malformed one
  /// is dropped and described (nothing the core holds changes): ServiceStatus with an unknown
  /// role or ready_trial outside -1 .. K + 1; TrialState with an unknown phase, index > N or a
  /// trial other than the current one; PlantTrial with an unknown outcome, theta_m, arm_acc or
  /// theta_a_encoder not N + 1 finite values and u not N (completed; aborted: at most that), or
  /// a trial other than the current one; EstimateTrial with theta_a_hat not N + 1 finite values, `missing` not increasing
  /// indices 0 .. N, or a trial other than the current one.
  /// A service's status received at `now` (the clock of step(); < 0: not tracked, as in
  /// tests that do not exercise liveness). A plant or controller whose ready_trial goes back
  /// (a restarted process reports -1) marks the current trial for a repeat.
  std::optional<Rejection> onStatus(const ilc::ServiceStatus& s, double now = -1.0);
  std::optional<Rejection> onTrialState(const ilc::TrialState& s);
  std::optional<Rejection> onPlantTrial(const ilc::PlantTrial& t);
  std::optional<Rejection> onEstimateTrial(const ilc::EstimateTrial& t);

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

 private:
  enum class State { kWaitServices, kResetting, kRunning, kFinishing, kWaitInput, kWaitRecorder,
                     kDone, kFailed };
  ilc::TrialControl control(ilc::TrialCommandKind kind) const;
  void enter(State s, double now);
  void repeatOrFail(Action& a, double now, const std::string& why);
  std::int32_t ready(ilc::ServiceRole role) const;
  std::optional<Rejection> currentTrial(const char* topic, std::int32_t trial) const;

  SupervisorSettings settings_;
  Eigen::VectorXd reference_;
  State state_ = State::kWaitServices;
  double entered_ = -1.0;
  std::optional<double> services_up_at_;  ///< when every needed service was first up
  std::map<int, double> last_seen_;       ///< role -> when its last status arrived
  std::optional<std::string> restarted_;  ///< a loop service restarted during this trial
  bool holding_ = false;                  ///< a needed service is silent: timeouts wait
  double last_reset_ = 0.0;               ///< when RESET of the current trial was last sent
  /// After a trial the plant aborted: START waits for a controller status sent after this
  /// (a controller that stopped answering may be gone; its last ready_trial is no proof).
  std::optional<double> controller_status_after_;
  int trial_ = 0;
  int attempt_ = 0;
  int repeats_total_ = 0;
  std::string failure_;
  std::map<int, std::int32_t> ready_;  // role -> ready_trial
  std::optional<ilc::TrialState> plant_state_;
  std::optional<ilc::PlantTrial> plant_trial_;
  std::optional<ilc::EstimateTrial> estimate_trial_;
  std::optional<double> trial0_error_;
  std::vector<TrialProgress> finished_;
};

}  // namespace flexarm::supervisor
