#pragma once
/// @file
/// The lifted matrices of report eq. (15) as operators, never formed: one channel of a
/// discrete-time system
///   z(t+1) = A z(t) + Bu u(t) + Br r(t),  z(0) = 0,  y(t) = C z(t),
/// over a trial of N samples with the lifted alignment of closed_loop.hpp:
///   Y = [y(1) .. y(N)] = Tr R + Tu U,  U = [u(0) .. u(N-1)],  R = [r(0) .. r(N-1)],
///   Tu(i, j) = C A^{i-j} Bu (blocks, i >= j).
/// Tu x and Tr r are forward simulations, Tu^T y a reverse-time (adjoint) simulation:
///   q(N-1) = C'y(N-1),  q(j) = C'y(j) + A'q(j+1),  (Tu^T y)(j) = Bu'q(j).
/// Each costs O(N n^2) time and O(n) memory beyond the result. Vectors are stacked per sample
/// (m entries of u(t), p of y(t)).

#include <Eigen/Dense>

#include "control/closed_loop.hpp"

namespace flexarm {

class TrialChannel {
 public:
  /// Sizes: A n x n, Bu n x m, Br n x q (q may be 0 columns: no reference input), C p x n,
  /// n, m, p >= 1, N >= 1. Throws std::invalid_argument on inconsistent sizes, non-finite
  /// entries or N < 1.
  TrialChannel(const Eigen::Ref<const Eigen::MatrixXd>& A,
               const Eigen::Ref<const Eigen::MatrixXd>& Bu,
               const Eigen::Ref<const Eigen::MatrixXd>& Br,
               const Eigen::Ref<const Eigen::MatrixXd>& C, int N);

  /// The channel u_ilc, ref -> C z of a closed loop (C of size 8). Throws as above.
  static TrialChannel fromClosedLoop(const ClosedLoop& cl,
                                     const Eigen::Ref<const Eigen::RowVectorXd>& C, int N);

  int samples() const noexcept { return N_; }
  int inputs() const noexcept { return static_cast<int>(Bu_.cols()); }
  int outputs() const noexcept { return static_cast<int>(C_.rows()); }
  const Eigen::MatrixXd& A() const noexcept { return A_; }
  const Eigen::MatrixXd& Bu() const noexcept { return Bu_; }
  const Eigen::MatrixXd& C() const noexcept { return C_; }

  /// Tu x (N p entries) for x of N m entries; empty (never throws) on another length.
  Eigen::VectorXd applyTu(const Eigen::Ref<const Eigen::VectorXd>& x) const;
  /// Tu^T y (N m entries) for y of N p entries; empty on another length.
  Eigen::VectorXd applyTuTranspose(const Eigen::Ref<const Eigen::VectorXd>& y) const;
  /// Tr r (N p entries) for r of N q entries; empty on another length.
  Eigen::VectorXd applyTr(const Eigen::Ref<const Eigen::VectorXd>& r) const;

 private:
  Eigen::VectorXd simulate(const Eigen::MatrixXd& B, const Eigen::Ref<const Eigen::VectorXd>& x) const;

  Eigen::MatrixXd A_, Bu_, Br_, C_;
  Eigen::MatrixXd At_, But_, Ct_;  // transposes for the adjoint
  int N_ = 0;
};

}  // namespace flexarm
