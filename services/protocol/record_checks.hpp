#pragma once
// The well-formedness checks of the trial-scoped messages: one place, used by every service
// and by flexarm-inject (which sends what they must refuse). A check looks at one message
// alone; where it stands in the experiment (which attempt, which trial) is TrialFollower's
// business. Each returns the first problem found as a Rejection whose topic is the message's
// topic ("flexarm/plant_trial", ...), field names the field (with its index, "theta_m[17]",
// or ".size" for a length), value the offending value printed (doubles with 17 digits), and
// why says what was expected; nullopt when the message is well formed. They never throw
// except std::bad_alloc (building a message).
//
// `n` is the trial's N (samples t = 0 .. N): the config's trialSamples(), or
// identificationSamples() for the identification trial.
#include <cstdint>
#include <optional>

#include "flexarm_idl/flexarm.h"
#include "protocol/rejection.hpp"

namespace flexarm::protocol {

namespace topic {
inline constexpr const char* kSensor = "flexarm/sensor";
inline constexpr const char* kCommand = "flexarm/command";
inline constexpr const char* kArmEstimate = "flexarm/arm_estimate";
inline constexpr const char* kIlcInput = "flexarm/ilc_input";
inline constexpr const char* kPlantTrial = "flexarm/plant_trial";
inline constexpr const char* kEstimateTrial = "flexarm/estimate_trial";
inline constexpr const char* kCommandTrial = "flexarm/command_trial";
inline constexpr const char* kTrialControl = "flexarm/trial_control";
inline constexpr const char* kTrialState = "flexarm/trial_state";
}  // namespace topic

// attempt >= 1; an outcome of the enum; completed: theta_m, arm_acc, theta_a_encoder N + 1
// values and u N values; aborted: at most that many; every value finite.
std::optional<Rejection> checkPlantTrial(const ilc::PlantTrial& m, std::uint32_t n);

// attempt >= 1; theta_a_hat N + 1 finite values; missing at most N + 1 indices, increasing,
// each <= N.
std::optional<Rejection> checkEstimateTrial(const ilc::EstimateTrial& m, std::uint32_t n);

// attempt >= 1; sensor_stamp_ns, u_fb, u_ilc, u N values each; u_fb, u_ilc, u finite; the
// non-zero stamps increasing (0: no command answered that sample).
std::optional<Rejection> checkCommandTrial(const ilc::CommandTrial& m, std::uint32_t n);

// The purpose of trial `trial` (>= 0; a trial < 0 passes) in learning iteration `iteration`
// (`field` names it in the rejection): a learning trial is iteration 0 .. trial (trial 0:
// iteration 0); an adjoint trial is trial >= 1 of iteration 0 .. trial - 1.
std::optional<Rejection> checkPurpose(const char* topic, std::int32_t trial,
                                      ilc::TrialPurpose purpose, std::int32_t iteration,
                                      const char* field);

// iteration >= 0; |sample_time - T| <= 1e-12; purpose known and learning_iteration as
// checkPurpose says; u N values, finite, |u| <= u_max (the feed-forward limit,
// ControllerSettings::ilcLimit(); `limit_key` names it in the rejection).
std::optional<Rejection> checkIlcInput(const ilc::IlcInput& m, std::uint32_t n, double T,
                                       double u_max, const char* limit_key = "controller.u_max");

// Loop samples: attempt >= 1, index <= N (a command: index < N, sample N has none), every
// double finite. A command's sensor_stamp_ns is not checked: 0 is the controller's
// stale-timeout command, well formed though it answers no sample.
std::optional<Rejection> checkSensorSample(const ilc::SensorSample& m, std::uint32_t n);
std::optional<Rejection> checkActuatorCommand(const ilc::ActuatorCommand& m, std::uint32_t n);
std::optional<Rejection> checkArmAngleEstimate(const ilc::ArmAngleEstimate& m, std::uint32_t n);

// A command of the enum; attempt >= 1 for RESET and START (the others may carry 0); RESET
// and START carry samples == n.
// (RESET and START, trial >= 0: purpose and iteration as checkPurpose says; trial < 0: a
// learning trial.)
std::optional<Rejection> checkTrialControl(const ilc::TrialControl& m, std::uint32_t n);

// A phase of the enum; index <= n; attempt >= 1 unless the phase is IDLE.
std::optional<Rejection> checkTrialState(const ilc::TrialState& m, std::uint32_t n);

}  // namespace flexarm::protocol
