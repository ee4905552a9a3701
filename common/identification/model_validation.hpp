#pragma once
/// @file
/// Validation of an identified flexible-joint model (method.md §2): simulation fit on data it
/// was not estimated on, residual tests, and the Bode data of the estimate.
///
/// Simulation: y_hat(t) = C x(t), x(t+1) = Ad x(t) + Bd (u(t) + d), [Ad, Bd] = c2dZoh at T.
/// The free integrator keeps any initial offset for ever, so the initial state of the
/// validation record is estimated: y_hat = O x0 + y_u with O(t, :) = C Ad^t and y_u the response
/// from x0 = 0 is linear in x0, and x0 = argmin ||y - O x0 - y_u|| (least squares, complete
/// orthogonal decomposition). That is what "compare" does with an estimated initial condition.
///
///   fit = 100 (1 - ||y - y_hat|| / ||y - mean(y)||)   [%]
///
/// Correlation tests at confidence level z (2.58: 99 %), N samples, lags 1 .. M or 0 .. M:
///   whiteness       r_e(tau) = sum_t e(t) e(t - tau) / sum_t e(t)^2
///   input-residual  r_eu(tau) = sum_t e(t) u(t - tau) / sqrt(sum e^2 sum u^2)
/// Under the hypothesis that e is white and independent of past u, each sqrt(N) r is
/// approximately N(0, 1), so the test passes when every |r(tau)| <= z / sqrt(N). Only
/// tau >= 0 (u leading e) is tested against the input: in closed loop e(t) enters later u.
/// Numerics only: no DDS, no logging.

#include <Eigen/Dense>

#include "identification/identification_data.hpp"
#include "model/flexible_joint.hpp"

namespace flexarm {

/// theta_m simulated from u alone. Sizes: u n, result n. Throws std::invalid_argument for
/// invalid params or T.
Eigen::VectorXd simulateMotorAngle(const FlexibleJointParams& params, double T,
                                   const Eigen::Ref<const Eigen::VectorXd>& u, double input_offset,
                                   const Eigen::Vector4d& x0);

/// 100 (1 - ||y - y_hat|| / ||y - mean(y)||). Throws std::invalid_argument for different sizes,
/// no samples or a constant y.
double fitPercent(const Eigen::Ref<const Eigen::VectorXd>& y,
                  const Eigen::Ref<const Eigen::VectorXd>& y_hat);

struct SimulationFit {
  double fit_percent = 0.0;
  Eigen::VectorXd simulated;                     ///< y_hat, n
  Eigen::Vector4d x0 = Eigen::Vector4d::Zero();  ///< estimated initial state
};

/// The simulation fit on `data`, initial state estimated (above). Throws std::invalid_argument
/// for invalid data or params, std::runtime_error if the least-squares solve fails.
SimulationFit simulationFit(const FlexibleJointParams& params, double input_offset,
                            const IdentificationData& data);

struct CorrelationTest {
  int first_lag = 0;             ///< lag of correlation(0)
  Eigen::VectorXd correlation;   ///< r(first_lag) .. r(max_lag)
  double bound = 0.0;            ///< z / sqrt(N)
  int outside = 0;               ///< lags with |r| > bound
  double max_abs = 0.0;          ///< max |r|
  bool passed = false;           ///< outside == 0
};

/// r_e(1 .. max_lag). Throws std::invalid_argument for max_lag < 1, max_lag >= N, z <= 0 or
/// an all-zero e.
CorrelationTest whitenessTest(const Eigen::Ref<const Eigen::VectorXd>& e, int max_lag = 25,
                              double z = 2.58);

/// r_eu(0 .. max_lag). Throws std::invalid_argument for different sizes, max_lag < 0,
/// max_lag >= N, z <= 0 or an all-zero e or u.
CorrelationTest inputResidualTest(const Eigen::Ref<const Eigen::VectorXd>& u,
                                  const Eigen::Ref<const Eigen::VectorXd>& e, int max_lag = 25,
                                  double z = 2.58);

struct BodeData {
  Eigen::VectorXd omega;            ///< [rad/s]
  Eigen::VectorXd magnitude_motor;  ///< |G(e^{j w T})| of u -> theta_m [rad/V]
  Eigen::VectorXd phase_motor;      ///< [deg], unwrapped along omega
  Eigen::VectorXd magnitude_arm;    ///< u -> theta_a [rad/V]
  Eigen::VectorXd phase_arm;        ///< [deg], unwrapped along omega
};

/// Frequency responses of the ZOH model, G(z) = c (z I - Ad)^{-1} Bd at z = e^{j w T}.
/// Precondition: 0 < omega <= pi / T, increasing. Throws std::invalid_argument otherwise or
/// for invalid params; std::runtime_error if z I - Ad is singular at a grid point.
BodeData bodeData(const FlexibleJointParams& params, double T,
                  const Eigen::Ref<const Eigen::VectorXd>& omega);

/// `points` logarithmically spaced values from lo to hi. Throws std::invalid_argument unless
/// 0 < lo < hi and points >= 2.
Eigen::VectorXd logFrequencyGrid(double lo, double hi, int points);

}  // namespace flexarm
