#pragma once
/// @file
/// Discrete LQR gain and steady-state Kalman predictor gain, both on top of solveDare.

#include <Eigen/Dense>

namespace flexarm {

struct LqrResult {
  Eigen::MatrixXd K;  ///< m x n; u = -K x minimises sum x^T Q x + u^T R u
  Eigen::MatrixXd P;  ///< n x n Riccati solution
  Eigen::VectorXcd closed_loop_poles;  ///< eigenvalues of A - B K
};

/// Sizes: A n x n, B n x m, Q n x n (symmetric PSD), R m x m (symmetric PD).
/// Throws what solveDare throws (std::invalid_argument, std::runtime_error).
LqrResult dlqr(const Eigen::Ref<const Eigen::MatrixXd>& A,
               const Eigen::Ref<const Eigen::MatrixXd>& B,
               const Eigen::Ref<const Eigen::MatrixXd>& Q,
               const Eigen::Ref<const Eigen::MatrixXd>& R);

struct KalmanResult {
  /// n x p predictor gain: xhat(t+1|t) = A xhat(t|t-1) + B u(t) + L (y(t) - C xhat(t|t-1)).
  Eigen::MatrixXd L;
  /// n x p filter gain: xhat(t|t) = xhat(t|t-1) + M (y(t) - C xhat(t|t-1)); L = A M.
  Eigen::MatrixXd M;
  Eigen::MatrixXd P;  ///< n x n stationary prediction error covariance
  Eigen::VectorXcd observer_poles;  ///< eigenvalues of A - L C
};

/// Steady-state Kalman gains of x(t+1) = A x + B u + w, y = C x + v, cov w = Qn, cov v = Rn.
/// Sizes: A n x n, C p x n, Qn n x n (symmetric PSD), Rn p x p (symmetric PD).
/// Throws what solveDare throws for the dual problem (A^T, C^T, Qn, Rn).
KalmanResult kalmanGains(const Eigen::Ref<const Eigen::MatrixXd>& A,
                         const Eigen::Ref<const Eigen::MatrixXd>& C,
                         const Eigen::Ref<const Eigen::MatrixXd>& Qn,
                         const Eigen::Ref<const Eigen::MatrixXd>& Rn);

}  // namespace flexarm
