#pragma once
/// @file
/// A learning law: from what the learner recorded of trial k to the input of trial k + 1.
///
/// The linear laws (norm_optimal, heuristic, gradient) are U(k+1) = Q U(k) + R E(k); they
/// expose that operator (IlcUpdater) for the analysis: spectral radius, predicted errors, the
/// frequency-domain condition. A nonlinear law (constrained: a QP with the actuator's limits
/// as constraints) has no such operator and says so (linearOperator() is null); so does a
/// law that uses no model (model_free).
///
/// Stacking as in ilc_updater.hpp: U = [u(0); ..; u(N-1)] (N m entries), E = [e(1); ..; e(N)]
/// (N p entries).

#include <Eigen/Dense>
#include <cstddef>
#include <memory>

#include "ilc/ilc_updater.hpp"

namespace flexarm {

/// What the learner holds of trial k when it computes U(k+1).
struct TrialData {
  Eigen::VectorXd U;  ///< U(k), N m: the feed-forward of trial k
  Eigen::VectorXd E;  ///< E(k), N p: r(1 .. N) minus what the law learns from (the estimate)
  /// The input the plant applied in trial k, u(0) .. u(N-1) (PlantTrial.u: feedback plus
  /// feed-forward after the controller's limits), N m entries; empty when not known.
  Eigen::VectorXd applied;
  /// E of the adjoint trial that followed trial k (a law with adjointTrials(): model_free),
  /// N p entries, r(1 .. N) minus the same signal as E; empty for the other laws.
  Eigen::VectorXd adjoint_E;
};

class LearningLaw {
 public:
  virtual ~LearningLaw() = default;

  virtual int samples() const noexcept = 0;  ///< N

  /// U(k+1) from trial k. Returns an empty vector (and never throws, except std::bad_alloc)
  /// when a vector the law needs has another length.
  virtual Eigen::VectorXd next(const TrialData& trial) const = 0;

  /// The law as U(k+1) = Q U(k) + R E(k), for the analysis; null when it has none.
  virtual const IlcUpdater* linearOperator() const noexcept = 0;

  /// Bytes of the matrices and recursions the law holds.
  virtual std::size_t memoryBytes() const noexcept = 0;

  /// Whether the law asks for an adjoint trial after each learning trial: then the learner
  /// runs adjointInput(trial k) as an extra trial and passes its error as
  /// TrialData::adjoint_E to next().
  virtual bool adjointTrials() const noexcept { return false; }

  /// The feed-forward of the adjoint trial after learning trial k (U, E of trial k); empty
  /// for a law without adjoint trials, or when U or E has another length. Never throws,
  /// except std::bad_alloc.
  virtual Eigen::VectorXd adjointInput(const TrialData& trial) const {
    (void)trial;
    return {};
  }
};

/// A linear law: next() = op.update(U, E); the applied input is not used.
class LinearLaw final : public LearningLaw {
 public:
  /// Throws std::invalid_argument when `op` is null.
  explicit LinearLaw(std::shared_ptr<const IlcUpdater> op);

  int samples() const noexcept override { return op_->samples(); }
  Eigen::VectorXd next(const TrialData& trial) const override;
  const IlcUpdater* linearOperator() const noexcept override { return op_.get(); }
  std::size_t memoryBytes() const noexcept override { return op_->memoryBytes(); }

 private:
  std::shared_ptr<const IlcUpdater> op_;
};

}  // namespace flexarm
