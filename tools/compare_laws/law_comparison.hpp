#pragma once
/// @file
/// The comparison of learning laws on the simulated rig (tools/lab compare-laws,
/// docs/ilc-update.md#comparing-the-laws). One process: each case is a whole experiment of
/// K + 1 trials on the rig simulator with the configured imperfections, closed by the pieces
/// the services run (study/estimator_study.hpp: the LQG, the eq. (10) estimate, the law's
/// update), with the same noise for every law and case (the simulator reseeds per trial from
/// the config's seed). The law is designed on the config's model; the mismatch sweep designs
/// it (the LQG, the estimate's Ja/k and the law) on the model with Ja and k scaled by s while
/// the simulated rig keeps simulator.model; the model-free law has no model, so there only the
/// LQG and the estimate change. Errors are of the true arm angle. Numerics only: no DDS, no
/// logging.

#include <Eigen/Dense>
#include <vector>

#include "config/experiment_config.hpp"

namespace flexarm::compare {

/// What a run of K + 1 trials says about convergence, from max|e_k| and rms(e_k), k = 0 .. K:
///   final_ratio            max|e_K| / max|e_0|
///   converged              max|e_K| < max|e_0|, and max|e_K| <= 2 min_k max|e_k| (it has not
///                          gone back up: a law at its noise floor wanders by some 20 % from
///                          trial to trial, a diverging one grows without bound), every value
///                          finite
///   iterations_to_converge the first k from which every max|e_j| (j >= k) is within 10 % of
///                          max|e_K|; -1 when not converged
struct Convergence {
  bool converged = false;
  int iterations_to_converge = -1;
  double final_ratio = 0.0;
  double final_rms = 0.0;
};

/// Throws std::invalid_argument when the two have other lengths or are empty.
Convergence judgeConvergence(const Eigen::Ref<const Eigen::VectorXd>& max_error,
                             const Eigen::Ref<const Eigen::VectorXd>& rms_error);

struct MismatchPoint {
  double scale = 1.0;  ///< Ja and k of the design model times this
  double final_ratio = 0.0;
  bool converged = false;
  /// The frequency-domain verdict (frequency_condition.hpp) of the law designed on the scaled
  /// model, with G of the simulator's true plant closed by that design's LQG, on 400
  /// frequencies up to Nyquist: only for a linear law (has_verdict; not constrained nor
  /// model_free, which have no operator).
  bool has_verdict = false;
  double frequency_max_factor = 0.0;  ///< max |Q - R G_true|
  bool frequency_holds = false;       ///< < 1: monotone convergence predicted
  /// The verdict and the run say the same: holds and converged, or violated and not converged
  /// (a violated verdict with a converged run is flagged: it may diverge later). True without
  /// a verdict.
  bool agrees = true;
};

struct LawResult {
  IlcLaw law = IlcLaw::kNormOptimal;
  Eigen::VectorXd max_error;  ///< k = 0 .. K, nominal design (scale 1)
  Eigen::VectorXd rms_error;  ///< k = 0 .. K
  Convergence convergence;
  /// The largest |u| applied over every trial, the adjoint trials included [V]
  double max_abs_u = 0.0;
  /// Trials on the rig: K + 1 learning trials, plus K adjoint trials for a law that asks for
  /// them (model_free: 2 K + 1). max_error and rms_error are of the learning trials only.
  int trials_used = 0;
  /// Samples the controller's limits changed in the learning trials k >= 1 and in every
  /// adjoint trial (trial 0 has no feed-forward: what it clamps no law can help).
  int clamped_learning = 0;
  std::vector<MismatchPoint> mismatch;
};

/// `cfg` with the design model's Ja and k times `scale` (> 0, finite); simulator.model (the
/// rig) unchanged. Throws std::invalid_argument for a bad scale.
ExperimentConfig withDesignModelScaled(const ExperimentConfig& cfg, double scale);

/// The law `law` (with cfg's parameters for it) over `iterations` >= 0 learning trials, and
/// once per entry of `scales`. Throws std::invalid_argument (bad scale, iterations < 0) and
/// what the design and the study throw.
LawResult compareLaw(const ExperimentConfig& cfg, IlcLaw law, int iterations,
                     const std::vector<double>& scales);

}  // namespace flexarm::compare
