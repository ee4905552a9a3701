#pragma once
/// @file
/// Grey-box prediction-error identification of the flexible joint (method.md §2, report §3).
///
/// Model structure: the physical model of flexible_joint.hpp with theta = (Ja, k, b, f, ktau)
/// free and Jm, r fixed, sampled with a zero-order hold at T ([Ad, Bd] = c2dZoh(A, B, T)), in
/// innovations form (report eq. 5)
///
///   x(t+1) = Ad(theta) x(t) + Bd(theta) (u(t) + d) + K(theta, eta) e(t),   x(0) = x0
///   y(t)   = C x(t) + e(t),                                   C = [0 0 1 0]  (theta_m)
///
/// e white; d [V] an input offset, which absorbs the mean removed from u
/// (identification_data.hpp) and any amplifier offset of a rig.
///
/// K(theta, eta) is the Kalman filter gain, as in the report: the steady-state Kalman predictor
/// gain (kalmanGains of control/lqr.hpp) of the model with a process noise w = [w_u, w_a]
/// entering through Gd = the ZOH of [B, [0, 1/Ja, 0, 0]^T] (a voltage disturbance at the input,
/// which is what Coulomb friction acts like, and a torque on the arm) and a measurement noise v
/// on theta_m, with std ratios
///
///   sigma_u / sigma_v = r0 + exp(eta_u) [V/rad],   sigma_a / sigma_v = r0 + exp(eta_a) [N m/rad],
///
/// r0 = kNoiseRatioFloor = 1e-3. The floor keeps the Riccati equation solvable when the data
/// say "no process noise" (eta -> -inf): at zero process noise the integrator's predictor pole
/// sits on the unit circle and no stabilising solution exists; at the floor the Kalman
/// bandwidth is a few hundredths of a rad/s, which changes no prediction over a record.
///
/// Why the noise is parameterised rather than K's 4 entries: a Kalman gain always gives a
/// stable predictor. With 4 free entries the optimum lies near the predictor's stability
/// boundary whenever the disturbance is mostly measurement noise (an encoder's rounding): the
/// plant's integrator puts a predictor pole on the unit circle at K = 0, V rises steeply on the
/// unstable side, and the search crawls along that edge (tried: hundreds of iterations, and
/// stalls away from the optimum on closed-loop data). The two ratios are what the data can
/// tell about the disturbance of a 4-state model with one input channel and one output.
///
/// The one-step predictor and the criterion:
///
///   xhat(t+1) = Ad xhat(t) + Bd (u(t) + d) + K eps(t),   eps(t) = y(t) - C xhat(t),
///   xhat(0) = x0,      V(z) = 1/2 sum_t eps(t)^2,
///
/// over the free parameters
///
///   z = [ln Ja, ln k, ln b, ln f, ln ktau,  eta_u, eta_a,  x0(0..3),  d]   (focus prediction, 12)
///   z = [ln Ja, ln k, ln b, ln f, ln ktau,                 x0(0..3),  d]   (focus simulation, 10)
///
/// Focus simulation fixes K = 0: eps is then the output error of a pure simulation (the model
/// is judged on what it predicts from u alone). Log-parameters keep theta > 0 without bounds.
///
/// Minimiser: Eigen's Levenberg-Marquardt (unsupported/Eigen/LevenbergMarquardt, MINPACK's
/// lmder: trust region, scaling by the Jacobian's column norms) with the Jacobian
/// d eps(t)/dz from the sensitivity recursion, S_j(t) = d xhat(t)/dp_j over
/// p = [ln theta, K(0..3), x0, d]:
///
///   S_j(t+1) = (Ad - K C) S_j(t) + dAd/dp_j xhat(t) + dBd/dp_j (u(t) + d)
///              + [p_j = K_i] e_i eps(t) + [p_j = d] Bd,        S_j(0) = [p_j = x0_i] e_i,
///   d eps(t)/dp_j = -C S_j(t),
///
/// then the chain rule through K(theta, eta): d eps/d ln theta_j = (d eps/d ln theta_j at
/// fixed K) + (d eps/dK) dK/d ln theta_j, d eps/d eta_i = (d eps/dK) dK/d eta_i. dAd/dp_j,
/// dBd/dp_j are the Frechet derivative of the matrix exponential, the upper-right block of
/// exp([[M, dM_j], [0, M]]) with M = [[A, B], [0, 0]] T (Van Loan 1978); dK/d(ln theta, eta)
/// are central differences of the Kalman gain (step 1e-6; the Riccati solution converges to
/// rounding, so they are good to about 1e-9).
///
/// Statistics: sigma^2 = eps' eps / (n - nz); cov(z) = sigma^2 (J' J)^+ (the pseudo-inverse of
/// the column-scaled J' J by its eigen-decomposition, eigenvalues below 1e-12 of the largest
/// dropped, so parameters the data cannot see, such as the noise ratios on noise-free data,
/// do not spoil the others); std(theta_j) = theta_j std(ln theta_j) (first
/// order). These are the standard deviations the model structure implies; where the rig's
/// disturbance is not of that structure (Coulomb friction is a function of the motor rate,
/// not white noise) the estimates also carry a bias the standard deviations do not show.
///
/// Numerics only: no DDS, no logging.

#include <Eigen/Dense>
#include <string>

#include "identification/identification_data.hpp"
#include "model/flexible_joint.hpp"

namespace flexarm {

enum class PemFocus { kPrediction, kSimulation };

/// "prediction" or "simulation".
const char* pemFocusName(PemFocus focus) noexcept;
/// Throws std::invalid_argument unless `name` is "prediction" or "simulation".
PemFocus parsePemFocus(const std::string& name);

/// Smallest noise ratio (see above).
inline constexpr double kNoiseRatioFloor = 1e-3;

/// The disturbance model of focus prediction: std ratios to the measurement noise.
struct NoiseRatios {
  double input = 100.0;  ///< sigma_u / sigma_v [V/rad], > kNoiseRatioFloor for packGreyBox
  double arm = 100.0;    ///< sigma_a / sigma_v [N m/rad], > kNoiseRatioFloor for packGreyBox
};

/// One model of the structure above.
struct GreyBoxModel {
  FlexibleJointParams params;                    ///< Ja, k, b, f, ktau free; Jm, r fixed
  NoiseRatios noise;                             ///< focus prediction
  Eigen::Vector4d K = Eigen::Vector4d::Zero();   ///< innovationsGain(params, T, noise), or 0
  Eigen::Vector4d x0 = Eigen::Vector4d::Zero();  ///< initial state
  double input_offset = 0.0;                     ///< d [V]
};

/// K(theta, eta): the steady-state Kalman predictor gain above (4 x 1).
/// Throws std::invalid_argument for invalid params, T or ratios (not finite and > 0);
/// std::runtime_error when the Riccati equation has no stabilising solution.
Eigen::Vector4d innovationsGain(const FlexibleJointParams& params, double T,
                                const NoiseRatios& noise);

/// nz: 12 for prediction, 10 for simulation.
int greyBoxParameterCount(PemFocus focus) noexcept;

/// z of a model (layout above). Throws std::invalid_argument when params.validate() does or
/// a noise ratio is not finite and > kNoiseRatioFloor (focus prediction).
Eigen::VectorXd packGreyBox(const GreyBoxModel& model, PemFocus focus);

/// The model of z with Jm and r from `fixed`; K = innovationsGain(params, T, noise) for focus
/// prediction, 0 for focus simulation (then noise keeps its defaults).
/// Throws std::invalid_argument when z has not greyBoxParameterCount(focus) entries, and what
/// innovationsGain throws.
GreyBoxModel unpackGreyBox(const Eigen::Ref<const Eigen::VectorXd>& z, PemFocus focus,
                           const FlexibleJointParams& fixed, double T);

struct PredictionErrors {
  Eigen::VectorXd eps;  ///< n: eps(t) = y(t) - C xhat(t)
  Eigen::MatrixXd J;    ///< n x nz: d eps / dz (empty unless asked for)
};

/// The prediction errors of `model` on `data`, K recomputed from model.params and model.noise
/// (focus prediction) or 0 (focus simulation), and, if `with_jacobian`, their Jacobian over z.
/// Sizes: data.u, data.y n >= 1. Throws std::invalid_argument for invalid params or ratios,
/// data.u and data.y of different sizes or a sample time that is not finite and > 0;
/// std::runtime_error when K has no solution (also for a perturbed model in the Jacobian).
PredictionErrors greyBoxPredictionErrors(const GreyBoxModel& model, PemFocus focus,
                                         const IdentificationData& data, bool with_jacobian);

struct GreyBoxOptions {
  PemFocus focus = PemFocus::kPrediction;
  int max_function_evaluations = 400;  ///< per minimisation (stage)
  double tolerance = 1e-10;  ///< relative tolerance on V and on z (MINPACK's ftol and xtol)
  NoiseRatios initial_noise;  ///< start of the noise ratios (focus prediction)
};

/// Standard deviations of the physical parameters (same units as the parameters).
struct PhysicalParamStd {
  double Ja = 0.0;
  double k = 0.0;
  double b = 0.0;
  double f = 0.0;
  double ktau = 0.0;
};

struct GreyBoxEstimate {
  GreyBoxModel model;
  PemFocus focus = PemFocus::kPrediction;
  PhysicalParamStd std;
  double input_offset_std = 0.0;
  Eigen::VectorXd residuals;   ///< eps on the estimation data at the estimate
  double noise_variance = 0.0; ///< sigma^2 = eps' eps / (n - nz), the innovations' variance
  /// Focus prediction: the noise stds the estimate implies, from sigma^2 = C P C' + sigma_v^2
  /// (P the Riccati solution): measurement [rad], input [V], arm torque [N m]. Simulation: 0.
  double measurement_noise_std = 0.0;
  double input_noise_std = 0.0;
  double arm_noise_std = 0.0;
  Eigen::MatrixXd covariance;  ///< nz x nz, of z
  double initial_cost = 0.0;   ///< V (output error) of the initial model
  double cost = 0.0;           ///< V at the estimate
  int iterations = 0;
  int function_evaluations = 0;
  int jacobian_evaluations = 0;
  bool converged = false;      ///< a tolerance was met (not: evaluations ran out)
  std::string status;          ///< the minimiser's stop reason, in words
};

/// Minimises V from `initial` (Ja, k, b, f, ktau as the start; Jm, r fixed from it).
///
/// Two stages. (1) Output error (focus simulation) from the initial model with
/// x0 = [y(0)/r, 0, y(0), 0], d = 0. (2) For focus prediction only: the full criterion from the
/// output-error estimate with the noise ratios at options.initial_noise. The output-error fit
/// is consistent whatever the disturbance (in open loop) and converges from far away in a few
/// iterations (the simulation of an integrating plant leaves no doubt about the gain), so the
/// second stage starts near the answer and only has to find the noise model.
/// `iterations`, `function_evaluations` and `jacobian_evaluations` add up both stages;
/// `converged` requires both to meet a tolerance; `status` is the last stage's.
///
/// Throws std::invalid_argument for invalid data (IdentificationData::validate with at least
/// 2 nz samples) or parameters, or options out of range (evaluations < 1, tolerance not in
/// (0, 1), ratios not finite and > kNoiseRatioFloor); std::runtime_error when the initial model's output
/// errors are not finite or the minimiser reports improper input.
GreyBoxEstimate estimateGreyBox(const IdentificationData& estimation,
                                const FlexibleJointParams& initial, const GreyBoxOptions& options);

}  // namespace flexarm
