#pragma once
/// @file
/// The inverse of a dense symmetric positive definite matrix, for when the whole of it is
/// needed (the lifted ILC's Q = I - A^{-1} Wu): A = L L^T (Eigen's blocked LLT), then
/// L^{-1} and L^{-T} L^{-1} by recursive blocked algorithms (LAPACK's trtri and lauum), each
/// N^3 / 3 flops in large products. N^3 flops in all, against 7 N^3 / 3 for LLT and the
/// solve of A X = I.

#include <Eigen/Dense>

namespace flexarm {

/// A (N x N, its lower triangle read) <- A^{-1}, both triangles written. Returns
/// Eigen::NumericalIssue, A then unspecified, when the Cholesky factorisation fails (A not
/// positive definite in floating point), Eigen::Success otherwise. Aborts (assert) when A is
/// not square.
Eigen::ComputationInfo invertSpdInPlace(Eigen::Ref<Eigen::MatrixXd> A);

/// A(i, j) <- A(j, i) for i < j: the upper triangle copied from the lower one (A N x N).
void mirrorLowerTriangle(Eigen::Ref<Eigen::MatrixXd> A);

}  // namespace flexarm
