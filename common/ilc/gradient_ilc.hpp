#pragma once
/// @file
/// The gradient ILC law: one steepest-descent step per trial on the criterion of report
/// eq. (16) without the step term,
///   J(U) = 1/2 ||E(U)||^2_We + 1/2 ||U||^2_Wu,  E(U) = E(k) - Tu (U - U(k)),
///   U(k+1) = U(k) - beta grad J(U(k)) = U(k) + beta (Tu^T We E(k) - Wu U(k)).
/// Tu^T is applied as a reverse-time simulation of the design model (trial_channel.hpp),
/// O(N n^2) per update; no N x N matrix is formed. Stacking as in ilc_updater.hpp (one input,
/// one output per sample: U = u(0) .. u(N-1), E = e(1) .. e(N)).
///
/// With the model as the plant the input obeys U(k+1) = (I - beta H) U(k) + beta Tu^T We E0,
/// H = Tu^T We Tu + Wu, symmetric positive semi-definite: it converges monotonically (in the
/// 2-norm of U, and J decreases every trial) for 0 < beta < 2 / lambda_max(H). `step` 0 asks
/// for beta = 1 / lambda_max(H), the step that puts every eigenvalue of I - beta H in [0, 1).
/// lambda_max(H) = ||We^(1/2) Tu||^2 + max Wu at most; it is estimated by Arnoldi
/// (matrix_free_analysis.hpp), from below, so the automatic step is below 2 / lambda_max.
///
/// The law is linear: Q = I - beta Wu, R = beta Tu^T We; Q^T y = y - beta Wu y and
/// R^T y = beta We Tu y (a forward simulation).

#include <Eigen/Dense>

#include "ilc/ilc_updater.hpp"
#include "ilc/trial_channel.hpp"

namespace flexarm {

struct GradientIlcSettings {
  double step = 0.0;  ///< beta > 0; 0: 1 / lambda_max(Tu^T We Tu + Wu)
  /// Wu = rho I for this law alone, >= 0 (0: no input term, the law minimises ||E||_We);
  /// < 0: the criterion's Wu (IlcWeights::wu, or rho when that is empty).
  double rho = -1.0;
};

class GradientIlc final : public IlcUpdater {
 public:
  /// `channel`: u_ilc -> the learned output of the design model (one input, one output, N
  /// samples). `weights.we` / `weights.wu`: N entries >= 0 each, or empty (all 1 / all rho).
  /// Throws std::invalid_argument naming the value: a channel with more than one input or
  /// output, weights of another length or negative or non-finite, step < 0 or not finite;
  /// std::runtime_error when the estimate of lambda_max(H) fails or is not > 0. A
  /// settings.rho >= 0 replaces the weights' Wu.
  GradientIlc(TrialChannel channel, const IlcWeights& weights, const GradientIlcSettings& settings);

  int samples() const noexcept override { return channel_.samples(); }
  double step() const noexcept { return beta_; }                       ///< beta in use
  double hessianNorm() const noexcept { return lambda_max_; }          ///< lambda_max(H) estimate
  double monotoneBound() const noexcept { return 2.0 / lambda_max_; }  ///< largest monotone beta

  /// U(k+1); empty (never throws, except std::bad_alloc) when U or E is not of length N.
  Eigen::VectorXd update(const Eigen::Ref<const Eigen::VectorXd>& U,
                         const Eigen::Ref<const Eigen::VectorXd>& E) const override;

  /// Q^T y = y - beta Wu y, R^T y = beta We Tu y; both empty when y is not of length N.
  void updateAdjoint(const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::VectorXd& qt_y,
                     Eigen::VectorXd& rt_y) const override;

  std::size_t memoryBytes() const noexcept override;

 private:
  TrialChannel channel_;
  Eigen::VectorXd we_, wu_;
  double lambda_max_ = 0.0;
  double beta_ = 0.0;
};

}  // namespace flexarm
