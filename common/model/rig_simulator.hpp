#pragma once
/// @file
/// The simulated lab rig: the true flexible-joint plant (flexible_joint.hpp) integrated from
/// sample to sample, seen through a real rig's sensors and actuator.
///
/// State x = [theta_a, dtheta_a, theta_m, dtheta_m]. Over one period [t T, (t+1) T) the input
/// is held (zero-order hold) at u_a = clamp(u, -u_max, u_max) and
///
///   x' = A x + B u_a + e4 tau_c(dtheta_m) / Jm,   tau_c(w) = -Fc tanh(w / eps),   e4 = [0 0 0 1]^T
///
/// i.e. the Coulomb torque acts on the motor equation only (the arm sees it through the spring).
/// Integration:
///   - no nonlinear term active (imperfections off, or Fc = 0): exact ZOH,
///     x(t+1) = Ad x(t) + Bd u_a with [Ad, Bd] = c2dZoh(A, B, T); saturation only changes u_a,
///     which is still held constant, so ZOH stays exact;
///   - Fc > 0 (with imperfections on): classical RK4 with n substeps of h = T / n, n the
///     smallest integer >= kMinSubsteps with h (rho(A) + Fc / (Jm eps)) <= kStepBound.
///
/// Friction model: the sign of the motor rate is smoothed, sign(w) ~ tanh(w / eps) with
/// eps = kFrictionRateScale = 1e-3 rad/s. Why not a stick-slip (Karnopp) model: the smoothed
/// right-hand side is Lipschitz, so a fixed-step RK4 converges at fourth order and every run is
/// deterministic and cheap; a switched model needs zero-crossing detection or chatters with a
/// fixed step. The price: no true sticking. Under a constant net torque tau with |tau| < Fc the
/// motor creeps at w = eps atanh(tau / Fc), a few mrad/s for |tau| < 0.99 Fc, far below the
/// motor rates of a trial (several rad/s). Near w = 0 the band acts as a viscous damping
/// Fc / eps on the motor, whose stiffness the choice of n above keeps inside RK4's stability
/// region.
///
/// Measurements (imperfections on): theta_m and theta_a rounded to the nearest encoder count
/// (step 2 pi / counts_per_rev); arm_acc = C_arm_acc x + accel_bias + N(0, accel_noise_std^2).
/// C_arm_acc x = A.row(1) x is the true arm acceleration: B and the Coulomb torque have no
/// component in the arm equation. With imperfections off: theta_m = x(2), theta_a = x(0),
/// arm_acc = C_arm_acc x exactly, and u_a = u.
///
/// Noise: std::mt19937_64 seeded by std::seed_seq from (seed, trial) on every reset(trial), and
/// normal deviates by the Box-Muller transform of its 53-bit uniforms. Both are fully specified
/// by the C++ standard and this file (std::normal_distribution is not), so a trial's noise
/// sequence is the same on every platform and standard library.
///
/// Numerics only: no DDS, no logging, no clock. Not thread-safe (one owner).

#include <Eigen/Dense>
#include <cstdint>
#include <random>

#include "model/flexible_joint.hpp"

namespace flexarm {

/// The rig: the true plant and its sensors and actuator (the `simulator:` section of an
/// experiment config, config/experiment_config.hpp).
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
  /// How much the rigs of a lab differ: rig P's Ja, k, b, f, ktau lie within +-spread
  /// (relative) of `plant`, drawn from (seed, P) by rigSettings() (rig_spread.hpp). 0: every
  /// rig is `plant`. In [0, 1). The simulator itself ignores it: it simulates `plant`.
  double spread = 0.0;
};

/// One sample of the rig's sensors.
struct RigMeasurement {
  double theta_m = 0.0;          ///< motor encoder [rad]
  double arm_acc = 0.0;          ///< accelerometer: arm angular acceleration [rad/s^2]
  double theta_a_encoder = 0.0;  ///< arm encoder [rad] (evaluation only)
};

/// round(angle / q) * q with q = 2 pi / counts_per_rev: the angle an incremental encoder with
/// counts_per_rev counts per revolution reports (counts taken from the home position at 0).
/// Precondition: counts_per_rev > 0.
double quantizeAngle(double angle, int counts_per_rev) noexcept;

class RigSimulator {
 public:
  /// eps of the smoothed sign tanh(w / eps) [rad/s].
  static constexpr double kFrictionRateScale = 1e-3;
  /// Fewest RK4 substeps per period when Coulomb friction is active.
  static constexpr int kMinSubsteps = 20;
  /// Bound on h * (rho(A) + Fc / (Jm eps)) for the RK4 substep h.
  static constexpr double kStepBound = 0.25;

  /// Validates `settings` and T and resets to trial 0.
  /// Throws std::invalid_argument naming the field: "T" (finite, > 0), "plant.<param>" (each
  /// finite, > 0), "motor_counts_per_rev", "arm_counts_per_rev" (> 0), "accel_noise_std"
  /// (finite, >= 0), "accel_bias" (finite), "u_max" (finite, > 0), "coulomb_friction"
  /// (finite, >= 0).
  RigSimulator(const SimulatorSettings& settings, double T);

  /// The start state of trial `trial`: x = 0, the noise stream reseeded from (seed, trial).
  /// Calling it twice with the same trial replays the same trial.
  void reset(int trial);

  /// Samples the sensors at the current state (draws one accelerometer noise value).
  RigMeasurement measure();

  /// Holds u over one period and advances the state by T. Returns the applied input u_a
  /// (saturated to +-u_max with imperfections on, u itself otherwise).
  /// Throws std::invalid_argument when u is not finite (the state is left unchanged).
  double apply(double u);

  /// x = [theta_a, dtheta_a, theta_m, dtheta_m] now.
  const Eigen::Vector4d& state() const noexcept { return x_; }

  /// Sets the state (for tests and for starting from a non-zero condition).
  /// Throws std::invalid_argument when an entry is not finite.
  void setState(const Eigen::Vector4d& x);

  double sampleTime() const noexcept { return T_; }
  int trial() const noexcept { return trial_; }
  const SimulatorSettings& settings() const noexcept { return settings_; }
  const FlexibleJointModel& model() const noexcept { return model_; }

  /// Whether apply() integrates the Coulomb friction with RK4 (imperfections on and Fc > 0).
  bool frictionActive() const noexcept { return friction_active_; }
  /// RK4 substeps per period when frictionActive(); 0 otherwise.
  int substeps() const noexcept { return substeps_; }

  /// The ZOH of the linear part at T (used when !frictionActive()).
  const Eigen::Matrix4d& Ad() const noexcept { return Ad_; }
  const Eigen::Vector4d& Bd() const noexcept { return Bd_; }

 private:
  Eigen::Vector4d derivative(const Eigen::Vector4d& x, double u) const noexcept;
  double standardNormal();

  SimulatorSettings settings_;
  double T_;
  FlexibleJointModel model_;
  Eigen::Matrix4d Ad_;
  Eigen::Vector4d Bd_;
  bool friction_active_ = false;
  int substeps_ = 0;
  double friction_accel_ = 0.0;  ///< Fc / Jm [rad/s^2]

  Eigen::Vector4d x_ = Eigen::Vector4d::Zero();
  int trial_ = 0;
  std::mt19937_64 rng_;
  bool has_spare_normal_ = false;
  double spare_normal_ = 0.0;
};

}  // namespace flexarm
