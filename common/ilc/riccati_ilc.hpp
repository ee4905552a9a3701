#pragma once
/// @file
/// The ILC update of report eqs. (18)-(20), computed exactly by a time-varying Riccati
/// recursion over the trial instead of N x N matrices.
///
/// The lifted model Y = Tu U (Y = [y(1) .. y(N)], U = [u(0) .. u(N-1)], Tu(i, j) = C A^{i-j} B)
/// is the state-space system driven by the increment v = U - U(k):
///   z(t+1) = A z(t) + B v(t),  z(0) = 0,  (Tu v)(t) = y(t+1) = Ct z(t) + Dt v(t),
///   Ct = C A, Dt = C B  (the output shifted one sample, so that the alignment is the lifted one).
/// The criterion of eq. (16) in v, halved, is a finite-horizon LQ problem
///   J = 1/2 sum_t |e(t) - Ct z - Dt v|^2_We(t) + |u_k(t) + v|^2_Wu(t) + lambda |v|^2,
/// with e(t) the t-th block of E(k). Dynamic programming with V_t(z) = 1/2 z'P_t z + s_t'z:
///   offline, backward from P_N = 0:
///     S_t = Dt'We Dt + Wu + lambda I + B'P_{t+1}B,   M_t = Dt'We Ct + B'P_{t+1}A,
///     K_t = S_t^{-1} M_t,   P_t = Ct'We Ct + A'P_{t+1}A - M_t'K_t;
///   per update, backward from s_N = 0:
///     g_t = -Dt'We e(t) + Wu u_k(t) + B's_{t+1},   w_t = S_t^{-1} g_t,
///     s_t = -Ct'We e(t) + A's_{t+1} - M_t'w_t      (M_t'w_t = K_t'g_t, as S_t = S_t');
///   then forward from z_0 = 0:
///     v_t = -K_t z_t - w_t,  u_{k+1}(t) = u_k(t) + v_t,  z_{t+1} = A z_t + B v_t.
/// P_t is the time-varying solution: near the end of the trial it is far from the stationary
/// one, which would give a wrong update there.
///
/// Cost: O(N n^3) to construct, O(N n m) memory (K_t and the Cholesky factor of S_t per
/// sample), O(N n^2) per update. n states, m inputs, p outputs. The arm's case, n = 8 and
/// m = p = 1, runs update, solveNormal and applyTu with fixed-size Eigen types over the same
/// stored K_t (a contiguous row per sample) and no work array of N besides the result.

#include <Eigen/Dense>
#include <vector>

#include "ilc/ilc_updater.hpp"

namespace flexarm {

class RiccatiIlc final : public IlcUpdater {
 public:
  /// The trial's model (A n x n, B n x m, C p x n, n, m, p >= 1) and length N >= 1, the weights
  /// stacked per sample (we: N p entries, wu: N m entries, or empty).
  /// Throws std::invalid_argument for inconsistent sizes, non-finite entries, a weight vector
  /// of another length, a negative or non-finite weight, lambda < 0 or lambda = 0 with some
  /// wu = 0; std::runtime_error when S_t is not positive definite (naming t).
  RiccatiIlc(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::MatrixXd>& B,
             const Eigen::Ref<const Eigen::MatrixXd>& C, int N, const IlcWeights& weights);

  int samples() const noexcept override { return N_; }
  int inputs() const noexcept override { return m_; }
  int outputs() const noexcept override { return p_; }
  int states() const noexcept { return n_; }
  double lambda() const noexcept { return lambda_; }

  /// U(k+1) as in the file comment; const and safe to call from several threads at once. Sizes: U of N m, E of N p entries; returns an empty vector
  /// (never throws, except std::bad_alloc) when they are not.
  Eigen::VectorXd update(const Eigen::Ref<const Eigen::VectorXd>& U,
                         const Eigen::Ref<const Eigen::VectorXd>& E) const override;

  /// x = (Wu + lambda I + Tu^T We Tu)^{-1} b (b of N m entries) by the same recursion; empty
  /// when b has another length.
  Eigen::VectorXd solveNormal(const Eigen::Ref<const Eigen::VectorXd>& b) const;

  /// With x = (Wu + lambda I + Tu^T We Tu)^{-1} y:  Q^T y = y - Wu x,  R^T y = We Tu x.
  void updateAdjoint(const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::VectorXd& qt_y,
                     Eigen::VectorXd& rt_y) const override;

  /// Tu x (N p entries) by forward simulation; empty when x is not of N m entries.
  Eigen::VectorXd applyTu(const Eigen::Ref<const Eigen::VectorXd>& x) const;

  /// K_t (m x n) and S_t (m x m, rebuilt from its factor), for tests and analysis.
  Eigen::MatrixXd gain(int t) const;
  Eigen::MatrixXd curvature(int t) const;

  std::size_t memoryBytes() const noexcept override;

 private:
  /// v = argmin 1/2 v'(Wu + lambda I + Tu'We Tu) v - (Tu'We e - c)'v, i.e.
  /// (Wu + lambda I + Tu'We Tu) v = Tu'We e - c. e: N p entries (or null for 0), c: N m.
  void solveIncrement(const double* e, const double* c, double* v) const;
  /// n = 8, m = p = 1 (the arm's closed loop): the same sweeps with fixed-size types.
  bool armCase() const noexcept { return n_ == 8 && m_ == 1 && p_ == 1; }
  /// update (kUpdate: out = x + v for x = U, c = Wu x) or solveNormal (out = v, c = -x, no e).
  template <bool kUpdate>
  void sweepArm(const double* x, const double* e, double* out) const;

  int n_ = 0, m_ = 0, p_ = 0, N_ = 0;
  double lambda_ = 0.0;
  Eigen::MatrixXd A_, B_, At_, Bt_;  // A, B and their transposes
  Eigen::MatrixXd Ct_, Dt_;          // C A, C B
  Eigen::VectorXd we_, wu_;          // N p, N m
  std::vector<double> K_;            // N blocks of m x n (column-major)
  std::vector<double> Lchol_;        // N blocks of m x m: lower Cholesky factor of S_t
};

}  // namespace flexarm
