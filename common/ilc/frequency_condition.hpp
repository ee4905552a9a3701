#pragma once
/// @file
/// The frequency-domain condition for monotone convergence of a linear ILC law,
///   |Q(e^{iw}) (1 - L(e^{iw}) G(e^{iw}))| = |Q(e^{iw}) - R(e^{iw}) G(e^{iw})| < 1,  R = Q L,
/// at normalised frequencies w = 2 pi f T in (0, pi]. It is the long-trial view of the
/// iteration operator Q - R Tu: the laws here are (near) Toeplitz in the lifted domain, and
/// for a trial much longer than the loop's impulse response the 2-norm of the lifted operator
/// approaches the largest |Q - R G| over w from below. The trial's ends (the filter from rest,
/// the Riccati recursion's horizon) are left out: the lifted analysis of
/// matrix_free_analysis.hpp is exact for them.
///
/// G is the lifted channel's response: E(t) = e(t + 1) is the first sample u(t) moves, so
///   G(w) = C (I - A e^{-iw})^{-1} B = sum_{j>=1} h(j) e^{-iw(j-1)},  h(j) = C A^{j-1} B,
/// the transfer function z C (zI - A)^{-1} B at z = e^{iw}. G of the design model gives Q and
/// R; G of another plant (the true one, or a nonparametric estimate) tests robustness.

#include <Eigen/Dense>

#include "ilc/heuristic_ilc.hpp"

namespace flexarm {

/// G(w) of (A, B, C) at each entry of `w` (A n x n, B n, C 1 x n): e^{iw} times
/// transferFunctionResponse (closed_loop.hpp). Throws std::invalid_argument on inconsistent
/// sizes or non-finite w, std::runtime_error when zI - A is singular (a pole of the loop on
/// the unit circle) at one of them.
Eigen::VectorXcd liftedFrequencyResponse(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                         const Eigen::Ref<const Eigen::VectorXd>& B,
                                         const Eigen::Ref<const Eigen::RowVectorXd>& C,
                                         const Eigen::Ref<const Eigen::VectorXd>& w);

/// Q(e^{iw}) and R(e^{iw}) = Q L of a law at the frequencies it was evaluated at.
struct LawFrequencyResponse {
  Eigen::VectorXcd Q;
  Eigen::VectorXcd R;
};

/// The norm-optimal law (ilc_updater.hpp) with We = 1, Wu = rho, designed on G_model:
///   Q = (lambda + |G|^2) / (rho + lambda + |G|^2),  R = conj(G) / (rho + lambda + |G|^2).
/// Throws std::invalid_argument unless lambda > 0 and rho >= 0 (finite).
LawFrequencyResponse normOptimalFrequencyResponse(const Eigen::Ref<const Eigen::VectorXcd>& G_model,
                                                  double lambda, double rho);

/// The gradient law (gradient_ilc.hpp) with We = 1, Wu = rho: Q = 1 - beta rho,
/// R = beta conj(G_model). Throws std::invalid_argument unless beta > 0 and rho >= 0 (finite).
LawFrequencyResponse gradientFrequencyResponse(const Eigen::Ref<const Eigen::VectorXcd>& G_model,
                                               double beta, double rho);

/// The heuristic law (heuristic_ilc.hpp), no model: Q = |H(e^{iw})|^2 (the Butterworth run
/// forward and backward), R = gamma Q e^{iw delta}. Throws what butterworthLowPass throws, and
/// std::invalid_argument for a gain not > 0 or a negative lead.
LawFrequencyResponse heuristicFrequencyResponse(const HeuristicIlcSettings& settings,
                                                double sample_time,
                                                const Eigen::Ref<const Eigen::VectorXd>& w);

struct ConvergenceCondition {
  Eigen::VectorXd factor;   ///< |Q - R G| at each frequency
  double max_factor = 0.0;  ///< its largest value
  Eigen::Index at = 0;      ///< the index where it is reached
  bool holds() const noexcept { return max_factor < 1.0; }
  double margin() const noexcept { return 1.0 - max_factor; }  ///< < 0: violated
};

/// |Q - R G_plant| for a law and a plant response at the same frequencies. Throws
/// std::invalid_argument when the lengths differ or are 0.
ConvergenceCondition convergenceCondition(const LawFrequencyResponse& law,
                                          const Eigen::Ref<const Eigen::VectorXcd>& G_plant);

}  // namespace flexarm
