#pragma once
/// @file
/// The sampled closed loop: a true plant under an LQG designed on a (possibly different) model,
/// its impulse responses, and the lifted (trial-domain) matrices of report eq. (15).
///
/// State z = [x; xhat] (8): x the true plant state, xhat the LQG's predictor state.
///   x(t+1)    = Ad x + Bd (u_fb + u_ilc)
///   xhat(t+1) = Ad_m xhat + Bd_m (u_fb + s u_ilc) + L (C x - C xhat),  s = observer_sees_ilc
///   u_fb      = -K xhat + Nbar r ref
/// Inputs: ref(t) (arm-angle reference) and u_ilc(t). Outputs: rows of length 8 on z.
///
/// Lifting (reference/README.md of the report set-up): U = [u(0) .. u(N-1)],
/// Y = [y(1) .. y(N)], Tu(i, j) = h(i - j + 1), h(j) = C A^{j-1} B, so that
/// Y = Tr [r(0) .. r(N-1)] + Tu U and E = [r(1) .. r(N)] - Y.

#include <Eigen/Dense>

#include "control/lqg.hpp"
#include "model/flexible_joint.hpp"

namespace flexarm {

struct ClosedLoop {
  Eigen::MatrixXd A;           ///< 8 x 8
  Eigen::VectorXd B_ref;       ///< 8
  Eigen::VectorXd B_ilc;       ///< 8
  Eigen::RowVectorXd C_arm;    ///< theta_a
  Eigen::RowVectorXd C_motor;  ///< theta_m
  Eigen::RowVectorXd C_arm_acc;  ///< d2theta_a/dt2 of the true plant
  double gear_ratio = 1.0;     ///< r of the true plant (theta_k = theta_m / r)
};

/// Closes the loop of the true plant `plant` (sampled at T) with `lqg`.
/// Throws std::invalid_argument for invalid params or T.
ClosedLoop composeClosedLoop(const FlexibleJointParams& plant, double T, const LqgDesign& lqg);

/// Output row of the eq. (10) estimate theta_m / r_hat - (Ja_hat / k_hat) d2theta_a/dt2 on z.
/// Throws std::invalid_argument unless r_hat > 0 and ja_over_k_hat >= 0 (both finite).
Eigen::RowVectorXd accelerometerEstimateRow(const ClosedLoop& cl, double r_hat,
                                            double ja_over_k_hat);

/// h(1) .. h(N) of (A, B, C): h(j) = C A^{j-1} B. Sizes: A n x n, B n, C 1 x n, N >= 1.
/// Throws std::invalid_argument on inconsistent sizes or N < 1.
Eigen::VectorXd impulseResponse(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                const Eigen::Ref<const Eigen::VectorXd>& B,
                                const Eigen::Ref<const Eigen::RowVectorXd>& C, int N);

/// N x N lower-triangular Toeplitz matrix T(i, j) = h(i - j) (0-based; h(0) is h(1) above).
Eigen::MatrixXd lowerToeplitz(const Eigen::Ref<const Eigen::VectorXd>& h);

struct LiftedChannel {
  Eigen::MatrixXd Tu;  ///< N x N, u_ilc -> output
  Eigen::MatrixXd Tr;  ///< N x N, ref -> output
};

/// The lifted matrices of the closed loop for the output row C (size 8), trial length N.
/// Throws std::invalid_argument on a wrong row size or N < 1.
LiftedChannel liftClosedLoop(const ClosedLoop& cl, const Eigen::Ref<const Eigen::RowVectorXd>& C,
                             int N);

/// C (zI - A)^{-1} B at z = e^{iw} for each normalised frequency w [rad/sample] (A n x n,
/// B n, C 1 x n). Throws std::invalid_argument on inconsistent sizes or a non-finite w,
/// std::runtime_error when zI - A is singular at one of them (a pole on the unit circle).
Eigen::VectorXcd transferFunctionResponse(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                          const Eigen::Ref<const Eigen::VectorXd>& B,
                                          const Eigen::Ref<const Eigen::RowVectorXd>& C,
                                          const Eigen::Ref<const Eigen::VectorXd>& w);

/// The plant's own responses u -> theta_m and u -> theta_a (ZOH at T), as
/// transferFunctionResponse. Throws as it does and for invalid params or T.
struct PlantResponse {
  Eigen::VectorXcd motor;
  Eigen::VectorXcd arm;
};
PlantResponse plantFrequencyResponse(const FlexibleJointParams& plant, double T,
                                     const Eigen::Ref<const Eigen::VectorXd>& w);

/// The lifted response u_ilc -> theta_a (E(t) = e(t + 1): the transfer function times e^{iw})
/// of the loop that `lqg` closes around a plant known only by its responses P_motor =
/// theta_m / u and P_arm = theta_a / u at the frequencies w (measured, or a model's):
///   G = e^{iw} P_arm (1 - s C_b) / (1 + C_y P_motor),
///   C_y = K (zI - F)^{-1} L,  C_b = K (zI - F)^{-1} Bd,  F = Ad - Bd K - L C,
/// the LQG's predictor form (u_fb = -K xhat), s = observer_sees_ilc. For a state-space plant
/// it equals the lifted response of composeClosedLoop's u_ilc -> theta_a. Throws
/// std::invalid_argument when the lengths differ, std::runtime_error as
/// transferFunctionResponse, or when 1 + C_y P_motor is 0 at some w.
Eigen::VectorXcd ilcChannelResponse(const LqgDesign& lqg,
                                    const Eigen::Ref<const Eigen::VectorXcd>& P_motor,
                                    const Eigen::Ref<const Eigen::VectorXcd>& P_arm,
                                    const Eigen::Ref<const Eigen::VectorXd>& w);

/// Time-domain simulation from z(0) = 0: returns y(1) .. y(N) for ref(0 .. N-1) and
/// u_ilc(0 .. N-1). Sizes: ref and u_ilc of length N (>= 1), C of size 8.
/// Throws std::invalid_argument on mismatched sizes.
Eigen::VectorXd simulateClosedLoop(const ClosedLoop& cl,
                                   const Eigen::Ref<const Eigen::RowVectorXd>& C,
                                   const Eigen::Ref<const Eigen::VectorXd>& ref,
                                   const Eigen::Ref<const Eigen::VectorXd>& u_ilc);

}  // namespace flexarm
