#pragma once
/// @file
/// Discrete algebraic Riccati equation
///   P = A^T P A - A^T P B (R + B^T P B)^{-1} B^T P A + Q,
/// solved by the structure-preserving doubling algorithm (SDA; Chu, Fan, Lin 2005). SDA needs
/// no eigenvector ordering and no inverse of A, converges quadratically, and stays accurate with
/// open-loop poles on the unit circle (the flexible arm has one at exactly z = 1) and lightly
/// damped zeros, as long as a stabilising solution exists.

#include <Eigen/Dense>

namespace flexarm {

struct DareResult {
  Eigen::MatrixXd P;  ///< n x n, symmetric, the stabilising solution
  Eigen::MatrixXd K;  ///< m x n, (R + B^T P B)^{-1} B^T P A, so that A - B K is stable
  Eigen::VectorXcd closed_loop_poles;  ///< n eigenvalues of A - B K
  double residual = 0.0;  ///< ||Riccati residual||_F / max(1, ||P||_F)
  int iterations = 0;
};

/// Sizes: A n x n, B n x m, Q n x n (symmetric, positive semidefinite), R m x m (symmetric,
/// positive definite).
/// Throws std::invalid_argument on inconsistent sizes, non-finite entries, or R not positive
/// definite; std::runtime_error when the iteration does not converge, the residual exceeds
/// 1e-8, or A - B K is not stable (no stabilising solution: (A, B) not stabilisable or
/// (Q, A) with an undetectable mode on the unit circle).
DareResult solveDare(const Eigen::Ref<const Eigen::MatrixXd>& A,
                     const Eigen::Ref<const Eigen::MatrixXd>& B,
                     const Eigen::Ref<const Eigen::MatrixXd>& Q,
                     const Eigen::Ref<const Eigen::MatrixXd>& R);

/// ||P - (A^T P A - A^T P B (R + B^T P B)^{-1} B^T P A + Q)||_F for any P (a test oracle).
double dareResidual(const Eigen::Ref<const Eigen::MatrixXd>& A,
                    const Eigen::Ref<const Eigen::MatrixXd>& B,
                    const Eigen::Ref<const Eigen::MatrixXd>& Q,
                    const Eigen::Ref<const Eigen::MatrixXd>& R,
                    const Eigen::Ref<const Eigen::MatrixXd>& P);

}  // namespace flexarm
