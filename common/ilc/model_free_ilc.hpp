#pragma once
/// @file
/// The model-free gradient law: gradient_ilc.hpp's steepest-descent step with Tu^T We E(k)
/// *measured* on the rig instead of computed from a model.
///
/// For a linear time-invariant single-input, single-output loop the lifted map Tu (U = u(0) ..
/// u(N-1) -> Y = y(1) .. y(N), lower-triangular Toeplitz) satisfies Tu^T = J Tu J, J the N x N
/// reversal. After learning trial k the learner runs one adjoint trial with the feed-forward
///   U_adj = U(k) + alpha J (We E(k)),  alpha = probe / max|We E(k)|
/// (a probe of `probe` volts at most on top of U(k)). Its error is E_adj = E(k) - alpha Tu J We
/// E(k) (the same reference, the same loop), so
///   Tu^T We E(k) = J (E(k) - E_adj) / alpha,
///   U(k+1) = U(k) + beta (J (E(k) - E_adj) / alpha - rho U(k)).
/// The law uses no model: beta is given (gradient_ilc.hpp: monotone for beta < 2 / ||Tu||^2 when
/// rho = 0), and each learning trial costs two trials on the rig. Noise in the two trials enters
/// the gradient divided by alpha: a larger probe measures it better, as long as the loop stays
/// linear (the controller does not clamp). O(N) per update; no state beyond the settings.

#include <Eigen/Dense>

#include "ilc/learning_law.hpp"

namespace flexarm {

struct ModelFreeIlcSettings {
  double step = 0.0;   ///< beta > 0 (required: the law has no model to pick it from)
  double probe = 0.5;  ///< max |U_adj - U(k)| [V], > 0
  double rho = 0.0;    ///< Wu = rho I, >= 0
};

class ModelFreeIlc final : public LearningLaw {
 public:
  /// `we`: N error weights >= 0, or empty (all 1). Throws std::invalid_argument naming the
  /// value: N < 1, we of another length or negative or not finite, step <= 0, probe <= 0, rho
  /// < 0, any of them not finite.
  ModelFreeIlc(int samples, const ModelFreeIlcSettings& settings,
               Eigen::VectorXd we = Eigen::VectorXd());

  int samples() const noexcept override { return N_; }
  const ModelFreeIlcSettings& settings() const noexcept { return s_; }

  /// alpha for E(k): probe / max|We E(k)| (1 when We E(k) is zero: the probe is then zero).
  /// NaN when E has another length.
  double probeScale(const Eigen::Ref<const Eigen::VectorXd>& E) const noexcept;

  /// U(k) + alpha J (We E(k)); empty when U or E is not of length N.
  Eigen::VectorXd adjointInput(const TrialData& trial) const override;

  /// The measured Tu^T We E(k) = J (E(k) - adjoint_E) / alpha; empty on a size mismatch.
  Eigen::VectorXd measuredGradient(const TrialData& trial) const;

  /// U(k) + beta (measuredGradient - rho U(k)); empty when U, E or adjoint_E is not of length N.
  Eigen::VectorXd next(const TrialData& trial) const override;

  const IlcUpdater* linearOperator() const noexcept override { return nullptr; }
  std::size_t memoryBytes() const noexcept override {
    return static_cast<std::size_t>(we_.size()) * sizeof(double);
  }
  bool adjointTrials() const noexcept override { return true; }

 private:
  int N_ = 0;
  ModelFreeIlcSettings s_;
  Eigen::VectorXd we_;
};

}  // namespace flexarm
