#pragma once
// IdentifierCore: the identification experiment of report §3 on the plant service, without
// DDS. It plays the supervisor's and the controller's parts for one trial, the identification
// trial kIdentificationTrial (-1) of N_id = cfg.identificationSamples() samples:
//
//   wait until the plant (and, unless told otherwise, the recorder) report status
//   RESET -1 -> plant READY -1 -> START -1
//   per SensorSample{P, -1, t}, t < N_id:  u_prbs(t) from the PRBS of cfg.identification,
//     open_loop:    u(t) = u_prbs(t)
//     closed_loop:  u(t) = u_prbs(t) - kp theta_m(t)
//     published as ActuatorCommand{u_ilc = u_prbs(t) (the excitation, the feed-forward part),
//     u_fb = -kp theta_m(t) (0 in open loop), u = clamp(u_ilc + u_fb, +-cfg.controller.u_max)},
//     so the recorder's command table keeps the excitation beside what was applied
//   PlantTrial{P, -1, COMPLETED} -> the record (applied u, theta_m): done
//   an aborted trial is repeated (up to max_repeats times), with the same PRBS.
//
// Why the PRBS is drawn in advance (PrbsSignal::sequence over N_id samples): a repeated trial
// then has the same excitation, and the record can be checked against it.
//
// Stale data: if the sensor stream of the running trial stops for longer than
// cfg.controller.stale_timeout, the command for the next index is sent once per gap from the
// last theta_m (a realtime plant would otherwise hold the previous command; a lockstep plant
// would time out), as the controller does.
//
// Every control carries the attempt (1, then +1 per repeat); a TrialState, SensorSample or
// PlantTrial of trial -1 is taken only when it carries the attempt under way (and only after
// its START): the plant's transient-local history may still hold an earlier attempt's record.
//
// Not thread-safe; one loop owns it. Never throws after construction except std::bad_alloc.
#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "config/experiment_config.hpp"
#include "flexarm_idl/flexarm.h"
#include "identification/identification_data.hpp"
#include "protocol/rejection.hpp"

namespace flexarm::identifier {

struct IdentifierSettings {
  std::uint32_t plant_id = 0;
  bool wait_for_recorder = true;  ///< START only once the recorder reports status
  int max_repeats = 2;            ///< repeats of an aborted identification trial
  double ready_timeout = 30.0;    ///< [s] services up; plant READY after RESET
  double trial_timeout = 600.0;   ///< [s] START to PlantTrial
};

// A dropped message, in StatusReporter::reject's terms.
using Rejection = protocol::Rejection;

class IdentifierCore {
 public:
  // Throws std::invalid_argument when cfg.identificationSamples() does (duration unusable),
  // or settings are out of range (max_repeats < 0, timeouts not > 0).
  IdentifierCore(const ExperimentConfig& cfg, const IdentifierSettings& settings);

  void onStatus(const ilc::ServiceStatus& s);
  void onTrialState(const ilc::TrialState& s);
  // The command answering a sample of the running identification trial, or nullopt: another
  // plant or trial, another attempt, no trial running, sample N_id (quietly), or a rejection
  // (lastRejection()): a sample of trial -1 that protocol::checkSensorSample refuses (attempt
  // 0, an index beyond N_id, a value not finite; whenever it comes), or an index at or below
  // one already answered.
  std::optional<ilc::ActuatorCommand> onSensor(const ilc::SensorSample& s, std::uint64_t now_ns);
  // nullopt when taken or ignored (another plant, trial or attempt, not expected now); a
  // rejection for a record of trial -1 that protocol::checkPlantTrial refuses with N = N_id
  // (attempt 0, an unknown outcome, a series of the wrong size, a value that is not finite).
  std::optional<Rejection> onPlantTrial(const ilc::PlantTrial& t);
  // The command for the next index once the sensor stream has been silent for longer than
  // the stale timeout (once per gap). Never throws.
  std::optional<ilc::ActuatorCommand> staleCommand(std::uint64_t now_ns) noexcept;

  struct Action {
    std::optional<ilc::TrialControl> control;  // to publish
    std::vector<std::string> log;              // progress and warnings, one line each
  };
  // Advances the state machine; `now` is monotonic time in seconds.
  Action step(double now);

  bool done() const noexcept { return state_ == State::kDone; }
  bool failed() const noexcept { return state_ == State::kFailed; }
  const std::string& failure() const noexcept { return failure_; }
  bool lastWasRejected() const noexcept { return rejected_; }
  const Rejection& lastRejection() const noexcept { return rejection_; }

  // Once done(): u(t) as applied by the plant and theta_m(t), t = 0 .. N_id - 1, at T.
  const IdentificationData& record() const noexcept { return record_; }
  // The PRBS u_prbs(0 .. N_id - 1).
  const Eigen::VectorXd& excitation() const noexcept { return prbs_; }
  int samples() const noexcept { return n_; }
  int attempts() const noexcept { return attempt_ + 1; }
  /// The attempt at trial -1 under way, as on the wire (1 for the first).
  std::uint32_t attempt() const noexcept { return static_cast<std::uint32_t>(attempt_) + 1; }
  // The command for sample t with theta_m, as onSensor builds it (for tests and tools).
  ilc::ActuatorCommand command(std::uint32_t t, double theta_m, std::uint64_t stamp_ns) const;

 private:
  enum class State { kWaitServices, kResetting, kRunning, kDone, kFailed };
  ilc::TrialControl control(ilc::TrialCommandKind kind) const;
  void enter(State s, double now);
  void repeatOrFail(Action& a, double now, const std::string& why);
  void reject(const char* topic, std::string field, std::string value, std::string why);

  IdentifierSettings settings_;
  int n_ = 0;
  double T_ = 0.0;
  double kp_ = 0.0;  // 0 in open loop
  double u_max_ = 0.0;
  std::uint64_t stale_ns_ = 0;
  Eigen::VectorXd prbs_;

  State state_ = State::kWaitServices;
  double entered_ = -1.0;
  int attempt_ = 0;
  std::string failure_;
  std::set<int> roles_seen_;
  std::optional<ilc::TrialState> plant_state_;
  std::uint32_t next_ = 0;  // next index to answer in the running attempt
  double last_theta_m_ = 0.0;
  std::uint64_t last_rx_ns_ = 0;
  std::optional<ilc::SensorSample> last_sample_;  // the sample answered last in this attempt
  bool stale_sent_ = false;
  std::optional<ilc::PlantTrial> plant_trial_;
  IdentificationData record_;
  bool rejected_ = false;
  Rejection rejection_;
};

}  // namespace flexarm::identifier
