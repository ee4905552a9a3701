#pragma once
/// @file
/// One YAML file describes an experiment (deploy/config/paper.yaml is the default).
///
///   model:        {Ja, k, b, f, ktau, Jm, r}                 required, all > 0
///   sample_time:  T [s]                                       required, > 0, divides duration
///   reference:    {final_angle, rest_before, accel_time, duration}        required
///   lqg:          {Q: [4], R, process_noise: {motor_input, arm_torque},
///                  measurement_noise, observer_sees_ilc}      required (observer_sees_ilc
///                                                             optional, default false)
///   ilc:          {lambda, rho, iterations, solver, we, wu}   required (solver: riccati |
///                                                             lifted, default riccati; we, wu
///                                                             optional lists of {from, to,
///                                                             value} windows)
///   estimator:    {kind, R1, R2, fa, Ja, k}                   optional
///   simulator:    {model: {...}, imperfections, motor_counts_per_rev, arm_counts_per_rev,
///                  accel_noise_std, accel_bias, u_max, coulomb_friction, seed,
///                  spread}                                    optional
///   controller:   {u_max, stale_timeout, du_max}              optional
///   identification: {duration, amplitude, change_probability, seed, mode, kp, focus,
///                  initial_guess_scale}                       optional (IdentificationSettings)
///
/// Every key is checked: an unknown key, a missing required key, a wrong type or an invalid
/// value raises ConfigError whose message names the key path (e.g. "model.Ja") and the value.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "control/lqg.hpp"
#include "estimation/arm_angle_estimator.hpp"
#include "ilc/constrained_ilc.hpp"
#include "ilc/gradient_ilc.hpp"
#include "ilc/heuristic_ilc.hpp"
#include "ilc/model_free_ilc.hpp"
#include "model/flexible_joint.hpp"
#include "model/rig_simulator.hpp"
#include "reference/s_curve.hpp"

namespace flexarm {

class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string key, const std::string& message)
      : std::runtime_error(message), key_(std::move(key)) {}
  /// The key path the error is about, e.g. "reference.duration".
  const std::string& key() const noexcept { return key_; }

 private:
  std::string key_;
};

/// A piecewise-constant weight over trial time: `value` on samples at times t with
/// from <= t < to (the trial's last sample also when to = duration).
struct WeightWindow {
  double from = 0.0;   ///< [s] >= 0
  double to = 0.0;     ///< [s] > from, <= duration
  double value = 0.0;  ///< >= 0
};

/// ilc.solver: how U(k+1) is computed; both give the same minimiser.
enum class IlcSolver {
  kRiccati,  ///< "riccati": RiccatiIlc, O(N) per update
  kLifted,   ///< "lifted": LiftedIlc, the N x N matrices of eqs. (19)-(20)
};

/// The config's spelling of `solver`: "riccati" or "lifted".
const char* ilcSolverName(IlcSolver solver) noexcept;

/// ilc.law: the learning law that computes U(k+1) from trial k (docs/ilc-update.md).
enum class IlcLaw {
  kNormOptimal,  ///< "norm_optimal": the quadratic criterion of eqs. (16)-(20), by ilc.solver
  kHeuristic,    ///< "heuristic": U(k+1) = Q (U(k) + gamma E(k) led by delta), ilc.heuristic
  kGradient,     ///< "gradient": U(k+1) = U(k) + beta (Tu^T We E(k) - Wu U(k)), ilc.gradient
  kConstrained,  ///< "constrained": norm_optimal's criterion under controller.u_max, du_max
  kModelFree,    ///< "model_free": gradient's step with Tu^T We E(k) measured by an adjoint
                 ///< trial after each learning trial, ilc.model_free
};

/// The config's spelling of `law`: "norm_optimal", "heuristic", "gradient", "constrained" or
/// "model_free".
const char* ilcLawName(IlcLaw law) noexcept;

/// Whether `law` runs an adjoint trial after each learning trial (model_free).
constexpr bool hasAdjointTrials(IlcLaw law) noexcept { return law == IlcLaw::kModelFree; }

/// The number of the last trial of K >= 0 learning iterations: K, or 2K for a law with
/// adjoint trials (learning iteration i in trial 2i, its adjoint trial 2i + 1).
constexpr int lastTrialNumber(IlcLaw law, int K) noexcept {
  return hasAdjointTrials(law) ? 2 * K : K;
}

struct IlcSettings {
  double lambda = 0.0023713737056616554;
  double rho = 0.00023713737056616554;
  int iterations = 20;
  IlcSolver solver = IlcSolver::kRiccati;  ///< norm_optimal's
  IlcLaw law = IlcLaw::kNormOptimal;
  /// The heuristic law's gain, lead, Q filter order and cut-off (ilc.heuristic; only with
  /// law: heuristic).
  HeuristicIlcSettings heuristic;
  /// The gradient law's step (ilc.gradient; only with law: gradient). Its We and Wu are the
  /// ones below (and rho), the criterion the norm-optimal law minimises.
  GradientIlcSettings gradient;
  /// The constrained law's margin and dual solver (ilc.constrained; only with law:
  /// constrained). Its criterion is norm_optimal's; its limits are controller.u_max, du_max.
  ConstrainedIlcSettings constrained;
  /// The model-free law's step, probe and rho (ilc.model_free; required with law: model_free,
  /// whose step no model can pick). Its We is the one below; it uses no model.
  ModelFreeIlcSettings model_free;
  /// Per-sample weights of eq. (16). Empty: We = I, Wu = rho I. Given: each sample takes the
  /// value of the window that holds its time, 0 outside every window (windows do not overlap).
  /// Error sample e(t) sits at t T, t = 1 .. N; input sample u(t) at t T, t = 0 .. N-1.
  std::vector<WeightWindow> we;
  std::vector<WeightWindow> wu;
};

struct EstimatorSettings {
  std::string kind = "accelerometer";  ///< accelerometer | kalman | model | encoder
  double R1 = 1.0;                     ///< arm-torque process noise variance [(N m)^2]
  double R2 = 1e-2;                    ///< accelerometer noise variance [(rad/s^2)^2]
  double fa = -1.0;  ///< arm friction in eq. (7) [N m s / rad]; < 0: the model's b
  double Ja = 0.0;   ///< Ja_hat; 0: the model's
  double k = 0.0;    ///< k_hat; 0: the model's
};

struct ControllerSettings {
  double u_max = 10.0;         ///< command clamp [V]
  double stale_timeout = 0.1;  ///< [s] without sensor data: command 0 V
  /// Rate limit [V per sample]: |u(t) - u(t-1)| <= du_max, u(-1) = 0 (the rig at rest).
  /// The paper experiment's largest step is 0.032 V, the identification PRBS's 2 amplitude.
  double du_max = 5.0;
  /// The largest feed-forward |u_ilc(t)| the learner, the controller and the recorder accept
  /// in an IlcInput [V]; 0: u_max. A sanity bound on the message, not an actuator limit: the
  /// constrained law may need a feed-forward beyond u_max that the feedback takes back.
  double ilc_max = 0.0;
  double ilcLimit() const noexcept { return ilc_max > 0.0 ? ilc_max : u_max; }
  const char* ilcLimitKey() const noexcept {
    return ilc_max > 0.0 ? "controller.ilc_max" : "controller.u_max";
  }
};

/// The identification experiment (report §3) that precedes the learning trials: a PRBS
/// (common/identification/prbs_signal.hpp) on the plant for `duration`, then the grey-box
/// estimate (common/identification/grey_box_pem.hpp) started from `model` times
/// `initial_guess_scale` (Ja, k, b, f, ktau; Jm and r as given).
struct IdentificationSettings {
  double duration = 100.0;          ///< [s], a multiple of sample_time
  double amplitude = 3.0;           ///< PRBS level [V], > 0
  double change_probability = 0.1;  ///< PRBS switching probability per sample, in (0, 1]
  std::uint64_t seed = 1;           ///< PRBS seed
  std::string mode = "open_loop";  ///< open_loop: u = u_prbs | closed_loop: u = u_prbs - kp theta_m
  double kp = 1.0;                 ///< closed_loop feedback gain [V/rad], > 0 there
  std::string focus = "prediction";  ///< prediction (K estimated) | simulation (output error)
  double initial_guess_scale = 1.5;  ///< start of the estimate: model x this, > 0
};

/// The trial number of the identification experiment on the DDS topics. Its records have
/// identificationSamples() + 1 samples; the learning services ignore it.
inline constexpr std::int32_t kIdentificationTrial = -1;

struct ExperimentConfig {
  FlexibleJointParams model;
  double sample_time = 0.016;
  SCurveSpec reference;
  LqgWeights lqg;
  IlcSettings ilc;
  EstimatorSettings estimator;
  SimulatorSettings simulator;
  ControllerSettings controller;
  IdentificationSettings identification;

  /// Samples after t = 0: duration / sample_time.
  int trialSamples() const;
  /// Samples of the identification trial after t = 0: identification.duration / sample_time.
  /// Throws std::invalid_argument when the duration is not a multiple of sample_time or the
  /// count is outside kMinIdentificationSamples .. kMaxTrialSamples - 1 (checked on parsing
  /// when the config has an identification section).
  int identificationSamples() const;
};

/// The smallest sample_time accepted [s], and the most values a trial record holds (the IDL's
/// ilc::kMaxTrialSamples): N + 1 = reference.duration / sample_time + 1 must not exceed it.
inline constexpr double kMinSampleTime = 1e-4;
inline constexpr int kMaxTrialSamples = 65536;

/// Parses and validates a YAML document. Throws ConfigError.
ExperimentConfig parseExperimentConfig(const std::string& yaml_text);

/// Reads and parses a file. Throws ConfigError (key "file" when it cannot be read).
ExperimentConfig loadExperimentConfig(const std::string& path);

/// Every key parseExperimentConfig accepts, as its path from the top of the document:
/// "sample_time", "model.Ja", "lqg.process_noise.motor_input", "simulator.model.Ja", and
/// "ilc.we[].from" for the keys of each element of a list. A key whose value is a mapping
/// (a section, "lqg.process_noise") or a list of mappings ("ilc.we") is listed by the keys
/// under it, not itself. The loader's unknown-key check uses the same table, and
/// docs/configuration.md documents exactly these keys (tested). Never throws except
/// std::bad_alloc.
std::vector<std::string> experimentConfigKeys();

/// The estimator's nominal parameters from the config (Ja_hat, k_hat default to the model's).
ArmEstimatorParams estimatorParams(const ExperimentConfig& cfg);

}  // namespace flexarm
