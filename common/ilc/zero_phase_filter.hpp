#pragma once
/// @file
/// The Q filter of a heuristic ILC law: a digital Butterworth low-pass (the bilinear transform
/// of the analog prototype, its cut-off pre-warped) run forward and then backward over a trial,
/// so that it has no phase.
///
/// Sections: the filter is a cascade of second-order sections (one first-order section for an
/// odd order), each y(t) = b0 x(t) + b1 x(t-1) + b2 x(t-2) - a1 y(t-1) - a2 y(t-2). Its
/// magnitude is |H(e^{iw})|^2 = 1 / (1 + (tan(w/2) / tan(pi fc T))^(2 n)): 1 at w = 0, 1/2 at the
/// cut-off, 0 at the Nyquist frequency.
///
/// Zero phase: F x = J B J B x, with B the causal filter from rest (zero initial conditions)
/// and J the reversal of the trial. With zero initial conditions B's lifted matrix is lower
/// triangular Toeplitz, B^T = J B J, so F^T = F: F is symmetric and positive semi-definite,
/// its frequency response |H|^2 away from the ends of the trial. No padding: the ends see the
/// filter start from rest (an ILC input starts and ends at rest in this lab's trials).

#include <complex>
#include <vector>

#include <Eigen/Dense>

namespace flexarm {

struct FilterSection {
  double b0 = 1.0, b1 = 0.0, b2 = 0.0;  ///< numerator
  double a1 = 0.0, a2 = 0.0;            ///< denominator, a0 = 1
};

/// The Butterworth low-pass of `order` (1 .. 8) with cut-off `cutoff_hz` for sample time
/// `sample_time` [s]: ceil(order / 2) sections. Throws std::invalid_argument for an order
/// outside 1 .. 8, a sample time not finite and > 0, or a cut-off not in (0, 1 / (2 T)).
std::vector<FilterSection> butterworthLowPass(int order, double cutoff_hz, double sample_time);

/// H(e^{i w}) of the cascade at the normalised frequency w = 2 pi f T [rad].
std::complex<double> frequencyResponse(const std::vector<FilterSection>& sections, double w);

/// B x: the cascade, causal, from rest. Same length as x.
Eigen::VectorXd filterForward(const std::vector<FilterSection>& sections,
                              const Eigen::Ref<const Eigen::VectorXd>& x);

/// F x = J B J B x (file comment): forward, then backward. Same length as x; symmetric.
Eigen::VectorXd filterZeroPhase(const std::vector<FilterSection>& sections,
                                const Eigen::Ref<const Eigen::VectorXd>& x);

/// y <- F y, as filterZeroPhase (the same arithmetic, the same result) without another vector.
void filterZeroPhaseInPlace(const std::vector<FilterSection>& sections,
                            Eigen::Ref<Eigen::VectorXd> y);

}  // namespace flexarm
