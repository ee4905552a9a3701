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
///   ilc:          {lambda, rho, iterations}                   required
///   estimator:    {kind, R1, R2, fa, Ja, k}                   optional
///   simulator:    {model: {...}, imperfections, motor_counts_per_rev, arm_counts_per_rev,
///                  accel_noise_std, accel_bias, u_max, coulomb_friction, seed}   optional
///   controller:   {u_max, stale_timeout}                      optional
///
/// Every key is checked: an unknown key, a missing required key, a wrong type or an invalid
/// value raises ConfigError whose message names the key path (e.g. "model.Ja") and the value.

#include <cstdint>
#include <stdexcept>
#include <string>

#include "control/lqg.hpp"
#include "estimation/arm_angle_estimator.hpp"
#include "model/flexible_joint.hpp"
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

struct IlcSettings {
  double lambda = 0.0023713737056616554;
  double rho = 0.00023713737056616554;
  int iterations = 20;
};

struct EstimatorSettings {
  std::string kind = "accelerometer";  ///< accelerometer | kalman | model | encoder
  double R1 = 1.0;     ///< arm-torque process noise variance [(N m)^2]
  double R2 = 1e-2;    ///< accelerometer noise variance [(rad/s^2)^2]
  double fa = -1.0;    ///< arm friction in eq. (7) [N m s / rad]; < 0: the model's b
  double Ja = 0.0;     ///< Ja_hat; 0: the model's
  double k = 0.0;      ///< k_hat; 0: the model's
};

struct SimulatorSettings {
  FlexibleJointParams plant;        ///< the true plant; default: the model section
  bool imperfections = true;        ///< false: ideal sensors and actuator, no friction
  int motor_counts_per_rev = 4096;  ///< motor encoder resolution
  int arm_counts_per_rev = 4096;    ///< arm encoder resolution
  double accel_noise_std = 0.05;    ///< [rad/s^2]
  double accel_bias = 0.0;          ///< [rad/s^2]
  double u_max = 10.0;              ///< actuator saturation [V]
  double coulomb_friction = 0.002;  ///< Coulomb friction torque on the motor [N m]
  std::uint64_t seed = 1;
};

struct ControllerSettings {
  double u_max = 10.0;          ///< command clamp [V]
  double stale_timeout = 0.1;   ///< [s] without sensor data: command 0 V
};

struct ExperimentConfig {
  FlexibleJointParams model;
  double sample_time = 0.016;
  SCurveSpec reference;
  LqgWeights lqg;
  IlcSettings ilc;
  EstimatorSettings estimator;
  SimulatorSettings simulator;
  ControllerSettings controller;

  /// Samples after t = 0: duration / sample_time.
  int trialSamples() const;
};

/// Parses and validates a YAML document. Throws ConfigError.
ExperimentConfig parseExperimentConfig(const std::string& yaml_text);

/// Reads and parses a file. Throws ConfigError (key "file" when it cannot be read).
ExperimentConfig loadExperimentConfig(const std::string& path);

/// The estimator's nominal parameters from the config (Ja_hat, k_hat default to the model's).
ArmEstimatorParams estimatorParams(const ExperimentConfig& cfg);

}  // namespace flexarm
