#pragma once
/// @file
/// The LQG feedback of report §3: LQR on the nominal discrete model plus a steady-state Kalman
/// predictor that measures the motor angle only, and a streaming controller.
///
///   u_fb(t)   = -K xhat(t|t-1) + Nbar r ref(t)
///   xhat(t+1) = Ad xhat + Bd (u_fb(t) [+ u_ilc(t)]) + L (theta_m(t) - C xhat)
///
/// ref is the arm-angle reference; r ref the motor-angle reference, so Nbar = K [1/r, 0, 1, 0]^T
/// gives zero steady-state error without an integrator. The ILC input is added at the plant
/// input; by default the observer does not see it (the ILC is an add-on to an existing loop).

#include <Eigen/Dense>

#include "model/flexible_joint.hpp"

namespace flexarm {

struct LqgWeights {
  Eigen::Vector4d Q = Eigen::Vector4d(0.0, 0.0, 10.0, 0.0);  ///< diagonal state weight
  double R = 1.0;                      ///< input weight
  double sigma_motor_input = 0.1;      ///< std of an input disturbance through B [V]
  double sigma_arm_torque = 0.1;       ///< std of a torque on the arm [N m]
  double sigma_measurement = 1e-3;     ///< std of the motor-angle measurement noise [rad]
  bool observer_sees_ilc = false;
};

struct LqgDesign {
  Eigen::Matrix4d Ad;                  ///< nominal ZOH model
  Eigen::Vector4d Bd;
  Eigen::RowVector4d C;                ///< [0 0 1 0]: theta_m
  Eigen::RowVector4d K;                ///< LQR gain (1 x 4)
  Eigen::Vector4d L;                   ///< Kalman predictor gain (4 x 1)
  Eigen::Vector4d M;                   ///< Kalman filter gain (4 x 1), L = Ad M
  double Nbar = 0.0;                   ///< K [1/r, 0, 1, 0]^T
  double r = 1.0;                      ///< gear ratio, so the reference gain is Nbar * r
  bool observer_sees_ilc = false;
  Eigen::VectorXcd controller_poles;   ///< eig(Ad - Bd K)
  Eigen::VectorXcd observer_poles;     ///< eig(Ad - L C)
};

/// Designs the LQG on the model `params` sampled at T.
/// Process noise: w = Gd [w_u, w_arm], Gd the ZOH of [B, [0, 1/Ja, 0, 0]^T], cov
/// diag(sigma_motor_input^2, sigma_arm_torque^2); measurement noise sigma_measurement^2.
/// Throws std::invalid_argument for invalid params, T <= 0, negative Q entries, R <= 0 or a
/// noise std that is negative or not finite (sigma_measurement must be > 0); std::runtime_error
/// when a Riccati equation has no stabilising solution.
LqgDesign designLqg(const FlexibleJointParams& params, double T, const LqgWeights& weights);

/// The LQG as a streaming object. The periodic step never throws.
class LqgController {
 public:
  explicit LqgController(const LqgDesign& design);

  struct Step {
    double u_fb = 0.0;   ///< feedback command for this sample [V]
    bool ok = false;     ///< false: an input was not finite; u_fb = 0 and the state is kept
  };

  /// One sample: returns u_fb(t) from xhat(t|t-1), then advances the observer with the
  /// measurement theta_m(t) (and u_ilc(t) when the design says the observer sees it).
  Step step(double theta_m, double ref, double u_ilc) noexcept;

  /// xhat(t|t-1) back to x0 (default: the origin).
  void reset(const Eigen::Vector4d& x0 = Eigen::Vector4d::Zero()) noexcept { xhat_ = x0; }

  const Eigen::Vector4d& stateEstimate() const noexcept { return xhat_; }
  const LqgDesign& design() const noexcept { return design_; }

 private:
  LqgDesign design_;
  Eigen::Vector4d xhat_ = Eigen::Vector4d::Zero();
};

}  // namespace flexarm
