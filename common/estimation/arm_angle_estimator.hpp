#pragma once
/// @file
/// Arm-angle estimators of report §4, as streaming objects (one call per sample).
///
/// With theta_k = theta_m / r the gear-side motor angle, the arm's torque balance is
///   Ja d2theta_a + fa dtheta_a - k (theta_k - theta_a) = 0.                          (7)
/// - AccelerometerEstimator, eq. (10): theta_a_hat = theta_k - (Ja/k) d2theta_a_meas.
/// - KalmanArmEstimator, eq. (8): stationary Kalman filter on (7), states (theta_a, dtheta_a),
///   input theta_k, measured output d2theta_a; R2 (accelerometer noise variance) is the knob:
///   large R2 ignores the accelerometer, small R2 approaches eq. (10).
/// - ModelArmEstimator: theta_k through the nominal relation (7) alone (the R2 -> inf limit).
/// - EncoderPassThrough: the arm encoder, for evaluation only.

#include <Eigen/Dense>
#include <memory>
#include <string>

namespace flexarm {

/// One sample of what the rig measures.
struct ArmSensorReading {
  double theta_m = 0.0;          ///< motor encoder [rad]
  double arm_acc = 0.0;          ///< accelerometer, arm angular acceleration [rad/s^2]
  double theta_a_encoder = 0.0;  ///< arm encoder [rad], evaluation only
};

/// Design data every estimator may use (nominal values, not the true plant's).
struct ArmEstimatorParams {
  double Ja = 0.0991;     ///< [kg m^2]
  double k = 35.1;        ///< [N m / rad]
  double r = 5.0;         ///< gear ratio
  double fa = 0.0924;     ///< arm friction in eq. (7) [N m s / rad] (default: the model's b)
  double T = 0.016;       ///< sample time [s]
  double R1 = 1.0;        ///< process noise: variance of a torque on the arm, per sample [(N m)^2]
  double R2 = 1e-2;       ///< accelerometer noise variance [(rad/s^2)^2]

  /// Throws std::invalid_argument naming the field: Ja, k, r, T, R1, R2 must be finite and > 0,
  /// fa finite and >= 0.
  void validate() const;
};

class ArmAngleEstimator {
 public:
  virtual ~ArmAngleEstimator() = default;
  /// The estimate theta_a_hat(t) after seeing sample t. Never throws; a non-finite input gives
  /// NaN and leaves the state unchanged.
  virtual double step(const ArmSensorReading& s) noexcept = 0;
  /// Back to rest at theta_a = theta_k = 0.
  virtual void reset() noexcept = 0;
  virtual std::string name() const = 0;
};

class AccelerometerEstimator final : public ArmAngleEstimator {
 public:
  explicit AccelerometerEstimator(const ArmEstimatorParams& p);
  double step(const ArmSensorReading& s) noexcept override;
  void reset() noexcept override {}
  std::string name() const override { return "accelerometer"; }

 private:
  double inv_r_;
  double ja_over_k_;
};

/// Discrete model of (7) used by the Kalman and model estimators: ZOH of theta_k,
///   xa(t+1) = F xa + G theta_k(t),  d2theta_a(t) = H xa + D theta_k(t).
struct ArmSubModel {
  Eigen::Matrix2d F;
  Eigen::Vector2d G;
  Eigen::RowVector2d H;
  double D = 0.0;
};
/// Throws std::invalid_argument if p.validate() does.
ArmSubModel armSubModel(const ArmEstimatorParams& p);

class KalmanArmEstimator final : public ArmAngleEstimator {
 public:
  /// Throws std::invalid_argument if p.validate() does; std::runtime_error if the Riccati
  /// equation has no stabilising solution.
  explicit KalmanArmEstimator(const ArmEstimatorParams& p);
  double step(const ArmSensorReading& s) noexcept override;
  void reset() noexcept override;
  std::string name() const override { return "kalman"; }
  const Eigen::Vector2d& filterGain() const noexcept { return M_; }

 private:
  ArmSubModel m_;
  double inv_r_;
  Eigen::Vector2d M_;            ///< filter gain
  Eigen::Vector2d xpred_;        ///< xa(t|t-1)
};

class ModelArmEstimator final : public ArmAngleEstimator {
 public:
  explicit ModelArmEstimator(const ArmEstimatorParams& p);
  double step(const ArmSensorReading& s) noexcept override;
  void reset() noexcept override { x_.setZero(); }
  std::string name() const override { return "model"; }

 private:
  ArmSubModel m_;
  double inv_r_;
  Eigen::Vector2d x_;            ///< xa(t) from theta_k(0 .. t-1)
};

class EncoderPassThrough final : public ArmAngleEstimator {
 public:
  double step(const ArmSensorReading& s) noexcept override;
  void reset() noexcept override {}
  std::string name() const override { return "encoder"; }
};

/// "accelerometer" (eq. 10), "kalman", "model" or "encoder".
/// Throws std::invalid_argument for another kind (naming it) or invalid params.
std::unique_ptr<ArmAngleEstimator> makeArmAngleEstimator(const std::string& kind,
                                                         const ArmEstimatorParams& p);

}  // namespace flexarm
