#pragma once
/// @file
/// Zero-order-hold discretisation.

#include <Eigen/Dense>

namespace flexarm {

struct DiscreteModel {
  Eigen::MatrixXd Ad;  ///< n x n, e^{A T}
  Eigen::MatrixXd Bd;  ///< n x m, (integral_0^T e^{A s} ds) B
};

/// Exact ZOH of x' = A x + B u at sample time T, from the matrix exponential of the augmented
/// matrix [[A, B], [0, 0]] T (Van Loan): its top blocks are [Ad, Bd].
/// Sizes: A n x n, B n x m (m >= 1).
/// Throws std::invalid_argument when A is not square, B has another row count, T is not finite
/// and > 0, or an entry of A or B is not finite.
DiscreteModel c2dZoh(const Eigen::Ref<const Eigen::MatrixXd>& A,
                     const Eigen::Ref<const Eigen::MatrixXd>& B, double T);

}  // namespace flexarm
