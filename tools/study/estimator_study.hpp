#pragma once
/// @file
/// The estimator study of report §4 and its ref. [5]: how the arm-angle estimate, and the ILC
/// it drives, suffer from an error in Ja_hat / k_hat and from the Kalman knob R2.
///
/// One case is a whole experiment of K + 1 trials on the rig simulator (rig_simulator.hpp, its
/// noise, quantisation and friction as configured), closed by the same pieces the services run:
///   u(t)      = clamp(u_fb(t) + u_k(t), +-controller.u_max),  u_fb from LqgController (lqg.hpp)
///   theta_a_hat(t) from the case's estimator, reset at t = 0 (arm_angle_estimator.hpp)
///   E_k       = [r(1) .. r(N)] - [theta_a_hat(1) .. theta_a_hat(N)]
///   U_{k+1}   = learning_law.next(U_k, E_k),  U_0 = 0   (the configured law of designExperiment)
/// A law with adjoint trials (model_free) gets, after learning trial k < K, one more trial with
/// the feed-forward learning_law.adjointInput(U_k, E_k), whose E is passed to next() as
/// adjoint_E: 2 K + 1 trials in all. The rig reseeds it as trial -1 - k (noise independent of
/// every learning trial's, as on a real rig, and the learning trials' noise the same as for any
/// other law).
/// The error in Ja_hat / k_hat is put on Ja_hat: Ja_hat = (1 + e) Ja_nominal, k_hat nominal
/// (the nominal values are the config's estimator section, i.e. estimatorParams()). The
/// measures use the true arm angle, the simulator's state x(0), not the quantised arm encoder:
///   max_error(k)          = max_{t=1..N} |r(t) - theta_a(t)|
///   max_error_estimate(k) = max_{t=1..N} |r(t) - theta_a_hat(t)|
///   estimate_rms_error(k) = sqrt(mean_{t=0..N} (theta_a_hat(t) - theta_a(t))^2)
/// Every case replays the same noise (the simulator reseeds per trial from the config's seed).
///
/// For the eq. (10) estimator the linear, noise-free prediction of the same case is added:
/// predictIlcMatrixFree with the learner's channel u_ilc, ref -> accelerometerEstimateRow(
/// true closed loop, r, (1 + e) Ja/k) and the error judged on theta_a of the true closed loop.
/// Numerics only: no DDS, no logging.

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "config/experiment_config.hpp"
#include "config/experiment_design.hpp"

namespace flexarm::study {

struct StudyCase {
  std::string estimator = "accelerometer";  ///< accelerometer | kalman | model
  double ja_over_k_error = 0.0;             ///< e: Ja_hat = (1 + e) Ja, e > -1
  double R2 = 0.0;                          ///< kalman only; <= 0: the config's R2
};

struct StudyCaseResult {
  StudyCase c;
  double R2 = 0.0;                     ///< the R2 used (kalman), else the config's
  Eigen::VectorXd max_error;           ///< k = 0 .. K, true theta_a
  Eigen::VectorXd max_error_estimate;  ///< k = 0 .. K, against the estimate
  Eigen::VectorXd rms_error;           ///< k = 0 .. K, rms_{t=1..N} (r - theta_a)
  Eigen::VectorXd estimate_rms_error;  ///< k = 0 .. K
  /// max |u(t)| applied (after the clamp), every trial (the adjoint trials too)
  double max_abs_u = 0.0;
  /// k = 0 .. K: samples of trial k the controller's limits changed (|u_fb + u_ilc| beyond
  /// controller.u_max, or a step beyond du_max), as the controller counts them.
  Eigen::VectorXi clamped;
  /// k = 0 .. K-1: the same for the adjoint trial after learning trial k; empty for a law
  /// without adjoint trials.
  Eigen::VectorXi clamped_adjoint;
  bool has_prediction = false;             ///< accelerometer cases
  Eigen::VectorXd predicted_max_error;     ///< k = 0 .. K (linear, noise-free; linear laws only)
  double predicted_spectral_radius = 0.0;  ///< rho(Q (I - L Tu_learn)), Krylov estimate
};

/// The ILC experiment of `c` over `iterations` learning trials (K >= 0) with the design `d` of
/// `cfg` (d = designExperiment(cfg)). Throws std::invalid_argument naming the field for an
/// unknown estimator ("estimator"), e <= -1 or not finite ("ja_over_k_error"), a non-finite R2,
/// iterations < 0, or estimator parameters the estimators reject; std::runtime_error when a
/// Riccati equation (Kalman) fails or the ILC update returns a wrong size.
StudyCaseResult runStudyCase(const ExperimentConfig& cfg, const ExperimentDesign& d,
                             const StudyCase& c, int iterations);

struct StudyVerdict {
  double factor = 1.5;                   ///< the bound on the final error's worst / nominal
  double final_error_ratio = 0.0;        ///< worst max_error(K) over the nominal's
  double estimate_rms_ratio = 0.0;       ///< worst estimate_rms_error(0) over the nominal's
  double estimate_rms_increase = 0.0;    ///< worst estimate_rms_error(0) - the nominal's [rad]
  double nominal_final_rms_error = 0.0;  ///< the nominal case's rms_error(K) [rad]
  bool converged = false;                ///< every case: max_error(K) < max_error(0)
  bool holds = false;                    ///< see judgeSweep
};

/// The report's claim for one estimator's Ja/k sweep `cases` (all of one estimator; one must
/// have e = 0). The estimate is rather insensitive to errors in Ja/k when, over the sweep,
///   - every case converges (max_error(K) < max_error(0)),
///   - the final ILC max error stays within `factor` times the nominal case's, and
///   - the mismatch adds less to the estimate's rms error (trial 0) than the rms error the
///     nominal ILC leaves after K iterations: the error the mismatch puts into the estimate
///     never becomes what limits the result.
/// estimate_rms_ratio is reported, not judged: for eq. (10) the added error is about
/// |e| (Ja/k) |d2theta_a|, so the ratio grows with |e| whatever the scale.
/// Throws std::invalid_argument when `cases` is empty, mixes estimators or lacks e = 0.
StudyVerdict judgeSweep(const std::vector<StudyCaseResult>& cases, double factor = 1.5);

}  // namespace flexarm::study
