#pragma once
/// @file
/// The constrained ILC law: the norm-optimal criterion of report eq. (16) subject to the
/// actuator's limits on the input the plant will apply in trial k + 1,
///   U(k+1) = argmin_U 1/2 U'H U - q'U      (H = Wu + lambda I + Tu'We Tu, q = H U*,
///                                           U* the unconstrained norm-optimal update)
///   subject to |v(t)| <= u_lim,  |v(t) - v(t-1)| <= du_lim,  |U(t)| <= ilc_lim,
///              t = 0 .. N-1,  v(-1) = 0,
/// where v = V(k) + Ta (U - U(k)) is the applied input (feedback plus feed-forward) predicted
/// from trial k's: Ta is the closed loop's map from the feed-forward to the applied input,
///   z(t+1) = A z(t) + B u_ilc(t),  z(0) = 0,  (Ta u_ilc)(t) = u_ilc(t) + C z(t),
/// and V(k) the input the plant applied in trial k (TrialData::applied) when the controller
/// applied it unclamped, else the model's prediction offset + Ta U(k). u_lim and du_lim are
/// controller.u_max and controller.du_max shrunk by `margin`, so that the rig's noise and the
/// model's error do not make the controller clamp what the law computed. The feed-forward
/// itself is bounded too (ilc_lim, controller.ilc_max less the margin): the controller refuses
/// an IlcInput beyond it (the protocol's check), whatever the feedback would take back.
///
/// Method: accelerated proximal gradient (FISTA, with adaptive restart) on the dual. With y
/// the 3N multipliers of the constraints o + M U in [-l, l] (M = [Ta; D Ta; I], D the first
/// difference), U(y) = U* - H^{-1} M'y, and each iteration costs one H^{-1} product (the
/// Riccati recursion, RiccatiIlc::solveNormal), one M and one M' product (forward and
/// reverse-time simulations): O(N n^2) time, O(N) memory, for any trial length. The step is
/// 1 / L with L = lambda_max(M H^{-1} M') from a power iteration at construction (times a
/// safety factor). It stops when the largest violation is below tolerance * min(u_lim,
/// du_lim) and the duality gap below tolerance * (1/2 U*'H U* + 1e-12).
///
/// The law is nonlinear: linearOperator() is null.

#include <Eigen/Dense>
#include <memory>

#include "ilc/learning_law.hpp"
#include "ilc/riccati_ilc.hpp"

namespace flexarm {

struct ConstrainedIlcSettings {
  double margin = 0.03;       ///< the law's limits are (1 - margin) u_max, du_max; in [0, 0.5)
  int max_iterations = 3000;  ///< dual iterations per update, >= 1
  double tolerance = 1e-7;    ///< relative stopping tolerance, in (0, 0.1]
};

/// The applied input of the closed loop as a function of the feed-forward U:
///   v = offset + Ta U,  (Ta U)(t) = U(t) + C z(t),  z(t+1) = A z(t) + B U(t),  z(0) = 0.
/// `offset`: the applied input with U = 0 (the reference's), N entries.
struct AppliedInputModel {
  Eigen::MatrixXd A;       ///< n x n
  Eigen::VectorXd B;       ///< n
  Eigen::RowVectorXd C;    ///< 1 x n
  Eigen::VectorXd offset;  ///< N
};

struct ActuatorLimits {
  double u_max = 10.0;   ///< |u(t)| <= u_max [V], > 0
  double du_max = 5.0;   ///< |u(t) - u(t-1)| <= du_max [V per sample], > 0
  double ilc_max = 0.0;  ///< |u_ilc(t)| <= ilc_max [V], > 0; 0: u_max
};

class ConstrainedIlc final : public LearningLaw {
 public:
  /// What one update did (solve()).
  struct Solution {
    Eigen::VectorXd U;           ///< U(k+1), N entries; empty on bad sizes
    Eigen::VectorXd applied;     ///< its predicted applied input v
    int iterations = 0;          ///< dual iterations run
    double max_violation = 0.0;  ///< largest predicted excess over the law's limits [V]
    double gap = 0.0;            ///< duality gap at the end
    bool converged = false;      ///< both stopping tests met before max_iterations
    bool measured_base = false;  ///< V(k) was the measured applied input (else the model's)
    int active = 0;              ///< constraints at their limit (multiplier != 0)
  };

  /// `criterion`: the norm-optimal update on the design model (one input, one output), whose
  /// criterion the law minimises. `applied`: the model of the applied input, of the same N
  /// (one input). Throws std::invalid_argument naming the value: a null criterion, more than
  /// one input or output, sizes that disagree, non-finite entries, u_max or du_max not > 0,
  /// ilc_max < 0 or not finite,
  /// margin outside [0, 0.5), max_iterations < 1, tolerance outside (0, 0.1];
  /// std::runtime_error when the power iteration finds no positive L.
  ConstrainedIlc(std::shared_ptr<const RiccatiIlc> criterion, AppliedInputModel applied,
                 const ActuatorLimits& limits, const ConstrainedIlcSettings& settings);

  int samples() const noexcept override { return N_; }
  /// solve(trial).U.
  Eigen::VectorXd next(const TrialData& trial) const override;
  const IlcUpdater* linearOperator() const noexcept override { return nullptr; }
  std::size_t memoryBytes() const noexcept override;

  /// The update with its diagnostics. Sizes: U of N, E of N, applied of N or empty. Never
  /// throws except std::bad_alloc; Solution::U is empty when a size is wrong.
  Solution solve(const TrialData& trial) const;

  /// Ta x (N entries) and Ta' y; empty on another length.
  Eigen::VectorXd applyTa(const Eigen::Ref<const Eigen::VectorXd>& x) const;
  Eigen::VectorXd applyTaTranspose(const Eigen::Ref<const Eigen::VectorXd>& y) const;

  double inputLimit() const noexcept { return u_lim_; }          ///< (1 - margin) u_max
  double rateLimit() const noexcept { return du_lim_; }          ///< (1 - margin) du_max
  double feedForwardLimit() const noexcept { return ilc_lim_; }  ///< (1 - margin) ilc_max
  double lipschitz() const noexcept { return L_; }               ///< L of the dual step
  const ActuatorLimits& limits() const noexcept { return limits_; }

 private:
  // out = M x = [Ta x; D Ta x; x] (3N) and out = M'y (N), into vectors of those sizes; the
  // dual iteration allocates nothing of size N but what the Riccati solve returns.
  void applyM(const Eigen::VectorXd& x, Eigen::VectorXd& out) const;
  void applyMt(const Eigen::VectorXd& y, Eigen::VectorXd& out, Eigen::VectorXd& scratch) const;
  // out(0 .. N-1) = Ta x, written through a pointer (no temporary).
  void applyTaInto(const double* x, double* out) const;

  std::shared_ptr<const RiccatiIlc> criterion_;
  AppliedInputModel applied_;
  Eigen::MatrixXd At_;
  ActuatorLimits limits_;
  ConstrainedIlcSettings settings_;
  int N_ = 0;
  double u_lim_ = 0.0, du_lim_ = 0.0, ilc_lim_ = 0.0, L_ = 0.0;
};

}  // namespace flexarm
