#pragma once
/// @file
/// A nonparametric estimate of a frequency response from an input-output record: Welch's
/// averaged cross-periodogram (H1 estimator),
///   P(e^{iw}) = S_yu(w) / S_uu(w),   coherence(w) = |S_yu|^2 / (S_uu S_yy)  in [0, 1],
/// with S_ab = sum over segments of A_s(w) conj(B_s(w)), A_s the DFT of segment s of a,
/// linearly detrended (a motor angle under a PRBS drifts: the integrator) and Hann-windowed.
/// Segments of `segment` samples overlap by `overlap`; the DFTs are FFTW's (r2c). The
/// frequencies are w_k = 2 pi k / segment, k = 1 .. segment / 2 (DC left out).
///
/// Alignment: y(t) responds to u(t - 1) and earlier (io_data.hpp: u(t) is applied over
/// [t, t + T), y(t) is measured at t), so P estimates C (zI - A)^{-1} B of the plant at
/// z = e^{iw}. Noise on y that is uncorrelated with u averages out of S_yu; the coherence says
/// where the estimate is trustworthy (close to 1: y is explained linearly by u).

#include <Eigen/Dense>

namespace flexarm {

struct SpectralOptions {
  int segment = 1024;    ///< samples per segment, >= 16 and <= the record's length
  double overlap = 0.5;  ///< fraction of a segment shared with the next, in [0, 0.9]
  /// The plant integrates (a motor angle): estimate the response to the differenced output
  /// y(t) - y(t - 1), whose spectrum is flat enough for the window's side lobes, and divide
  /// by 1 - e^{-iw}. Without it the 1/w^2 power of the angle at low frequencies leaks into
  /// every bin (measured: 10 % error on the report's plant instead of 1 %).
  bool integrating = false;
};

struct FrequencyResponseEstimate {
  Eigen::VectorXd w;          ///< normalised frequencies [rad/sample], ascending, in (0, pi]
  Eigen::VectorXcd response;  ///< P(e^{iw})
  Eigen::VectorXd coherence;  ///< in [0, 1]
  int segments = 0;           ///< averaged
};

/// With options.integrating, y loses its first sample to the difference (the estimate uses
/// u(1 ..), y(1 ..) - y(0 ..)). Throws std::invalid_argument naming the value: u and y of
/// different lengths, a
/// non-finite sample (with its index), segment < 16 or longer than the record, overlap outside
/// [0, 0.9]; std::runtime_error when FFTW cannot make its plan or the input has no power.
FrequencyResponseEstimate estimateFrequencyResponse(const Eigen::Ref<const Eigen::VectorXd>& u,
                                                    const Eigen::Ref<const Eigen::VectorXd>& y,
                                                    const SpectralOptions& options = {});

}  // namespace flexarm
