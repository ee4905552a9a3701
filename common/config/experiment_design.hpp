#pragma once
/// @file
/// Everything the experiment computes before it runs, from one configuration: the LQG on the
/// model, the sampled reference, the closed loop (model = plant), the ILC update of the
/// configured solver and its predicted behaviour. Shared by the design tool, the learner and
/// the tests.
///
/// The N x N lifted matrices (`arm`, `arm_estimate`, the LiftedIlc `ilc`) are formed only when
/// the configured solver is `lifted` or DesignOptions::lifted asks for the lifted analysis:
/// O(N^2) memory and O(N^3) time. Otherwise the design is O(N) (the Riccati recursion) and
/// the analysis is matrix-free (matrix_free_analysis.hpp).

#include <Eigen/Dense>
#include <memory>

#include "config/experiment_config.hpp"
#include "control/closed_loop.hpp"
#include "control/lqg.hpp"
#include "ilc/constrained_ilc.hpp"
#include "ilc/frequency_condition.hpp"
#include "ilc/ilc_updater.hpp"
#include "ilc/learning_law.hpp"
#include "ilc/lifted_ilc.hpp"
#include "ilc/matrix_free_analysis.hpp"
#include "ilc/trial_channel.hpp"
#include "reference/s_curve.hpp"

namespace flexarm {

/// The longest trial the lifted matrices are formed for: 8000 x 8000 doubles are 512 MB per
/// matrix, and the lifted set-up holds about six of them.
inline constexpr int kMaxLiftedSamples = 8000;

struct DesignOptions {
  /// Form the lifted matrices and the LiftedIlc even when the solver is riccati.
  bool lifted = false;
};

struct ExperimentDesign {
  int N = 0;  ///< samples after t = 0
  LqgDesign lqg;
  SCurve reference;                   ///< N + 1 samples
  Eigen::VectorXd ref_in;             ///< r(0) .. r(N-1)
  Eigen::VectorXd ref_out;            ///< r(1) .. r(N)
  ClosedLoop closed_loop;             ///< model as plant
  Eigen::RowVectorXd estimate_row;    ///< eq. (10) estimate with the nominal Ja/k, on z (8)
  IlcWeights weights;                 ///< the per-sample We, Wu of the config (N entries each)
  IlcLaw law = IlcLaw::kNormOptimal;  ///< cfg.ilc.law
  /// The learning law of cfg.ilc.law (norm_optimal: by cfg.ilc.solver); what the learner runs.
  std::shared_ptr<const LearningLaw> learning_law;
  /// Its linear operator (= learning_law->linearOperator()); null for a nonlinear law
  /// (constrained), which has none: the analysis of the linear laws does not apply to it.
  std::shared_ptr<const IlcUpdater> updater;
  /// The applied input (feedback plus feed-forward) of the design's closed loop as a function
  /// of the feed-forward (constrained_ilc.hpp); always formed, O(N) memory.
  AppliedInputModel applied_input;

  bool lifted = false;                   ///< the three members below are formed
  LiftedChannel arm;                     ///< u_ilc, ref -> theta_a (N x N)
  LiftedChannel arm_estimate;            ///< u_ilc, ref -> eq. (10) estimate (N x N)
  std::shared_ptr<const LiftedIlc> ilc;  ///< the norm-optimal update, designed on `arm`

  /// The arm and estimate channels as operators (always available, O(1) memory in N).
  TrialChannel armChannel() const;
  TrialChannel estimateChannel() const;
};

/// The closed loop's applied input u(t) = u_fb(t) + u_ilc(t), t = 0 .. N-1, as
/// offset + Ta U_ilc: u_fb(t) = -K xhat(t) + Nbar r ref(t) of the LQG (lqg.hpp), with the
/// reference's part in `offset` (ref_in of N samples).
AppliedInputModel appliedInputModel(const ClosedLoop& cl, const LqgDesign& lqg,
                                    const Eigen::Ref<const Eigen::VectorXd>& ref_in);

/// Throws ConfigError-free exceptions of the numerics: std::invalid_argument for inconsistent
/// values or lifted matrices asked for a trial longer than kMaxLiftedSamples,
/// std::runtime_error when a Riccati equation or a factorisation fails.
ExperimentDesign designExperiment(const ExperimentConfig& cfg, const DesignOptions& options = {});

/// The per-sample weight vector of `windows` (IlcSettings::we/wu) over samples at times
/// (first + i) T, i = 0 .. N-1; `fallback` everywhere when `windows` is empty.
Eigen::VectorXd windowWeights(const std::vector<WeightWindow>& windows, int N, double T, int first,
                              double fallback);

/// The law's Q(e^{iw}) and R(e^{iw}) of frequency_condition.hpp at the normalised frequencies
/// w = omega T, designed on the model's lifted response G_model (d.closed_loop, theta_a).
/// The per-sample windows ilc.we / ilc.wu have no frequency response: the norm-optimal and
/// gradient laws are taken with We = 1 and Wu = rho. Throws what frequency_condition.hpp throws.
LawFrequencyResponse lawFrequencyResponse(const ExperimentDesign& d, const ExperimentConfig& cfg,
                                          const Eigen::Ref<const Eigen::VectorXcd>& G_model,
                                          const Eigen::Ref<const Eigen::VectorXd>& w);

/// Predicted max|e_k| etc. with the model as the plant; the ILC measures theta_a itself
/// (`learn_on_estimate` false) or the eq. (10) estimate (true); the error is judged on theta_a.
/// Lifted (dense eigenvalues and SVD) when the design is lifted and the law norm_optimal,
/// else matrix-free (the updater's operators, whatever the law) with
/// `options` (Krylov estimates of the spectral radius and the norm). Throws
/// std::invalid_argument for a law without a linear operator (constrained).
IlcPrediction predictNominal(const ExperimentDesign& d, int iterations, bool learn_on_estimate,
                             const MatrixFreeOptions& options = {});

}  // namespace flexarm
