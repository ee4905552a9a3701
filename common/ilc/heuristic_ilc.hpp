#pragma once
/// @file
/// The heuristic ILC law (Q-filtered, with phase lead):
///   U(k+1) = F (U(k) + gamma S_delta E(k)),
/// F the zero-phase Butterworth low-pass of zero_phase_filter.hpp, gamma the learning gain and
/// S_delta a lead of delta samples on the error: (S_delta E)(t) = E(t + delta) for
/// t + delta <= N - 1, else 0. The lifted stacking is the one of ilc_updater.hpp (U = u(0) ..
/// u(N-1), E = e(1) .. e(N)): E(t) is already the first sample that u(t) moves, so delta = 0
/// learns from e(t + 1), delta = d from e(t + 1 + d). One input and one output per sample.
///
/// The law is linear: Q = F and R = gamma F S_delta, so it is an IlcUpdater and the
/// matrix-free analysis (spectral radius, predicted errors) applies. F is symmetric
/// (zero_phase_filter.hpp), so Q^T y = F y and R^T y = gamma S_delta^T F y, with
/// (S_delta^T y)(t) = y(t - delta) for t >= delta, else 0.
///
/// Cost: O(N order) per update, O(order) memory.

#include <vector>

#include <Eigen/Dense>

#include "ilc/ilc_updater.hpp"
#include "ilc/zero_phase_filter.hpp"

namespace flexarm {

/// The defaults suit the report's rig (T = 0.016 s, the LQG of deploy/config/paper.yaml):
/// flexarm-design predicts a spectral radius of 0.82 and 0.19 % of trial 0's max error after
/// 20 trials (docs/ilc-update.md#the-heuristic-law).
struct HeuristicIlcSettings {
  double gain = 10.0;      ///< gamma, > 0
  int lead = 9;            ///< delta [samples], 0 .. N - 1
  int filter_order = 2;    ///< of the Butterworth Q filter, 1 .. 8
  double cutoff_hz = 5.0;  ///< its cut-off, in (0, 1 / (2 T))
};

class HeuristicIlc final : public IlcUpdater {
 public:
  /// N >= 1 samples of sample time T [s]. Throws std::invalid_argument naming the setting and
  /// its value: N < 1, gain not finite and > 0, lead outside 0 .. N - 1, and what
  /// butterworthLowPass refuses.
  HeuristicIlc(int N, double sample_time, const HeuristicIlcSettings& settings);

  int samples() const noexcept override { return N_; }
  const HeuristicIlcSettings& settings() const noexcept { return settings_; }
  const std::vector<FilterSection>& filter() const noexcept { return sections_; }

  /// U(k+1); an empty vector (never throws, except std::bad_alloc) when U or E is not of
  /// length N.
  Eigen::VectorXd update(const Eigen::Ref<const Eigen::VectorXd>& U,
                         const Eigen::Ref<const Eigen::VectorXd>& E) const override;

  /// Q^T y = F y, R^T y = gamma S_delta^T F y; both empty when y is not of length N.
  void updateAdjoint(const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::VectorXd& qt_y,
                     Eigen::VectorXd& rt_y) const override;

  std::size_t memoryBytes() const noexcept override {
    return sizeof(*this) + sections_.size() * sizeof(FilterSection);
  }

 private:
  int N_;
  HeuristicIlcSettings settings_;
  std::vector<FilterSection> sections_;
};

}  // namespace flexarm
