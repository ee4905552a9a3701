#pragma once
/// @file
/// The record an identification works on: the applied motor voltage u and the measured motor
/// angle theta_m, sampled at T, and its preparation as in report §3: means removed, then split
/// into an estimation half and a validation half.
///
/// Sample t pairs u(t), held over [t T, (t+1) T), with y(t) = theta_m(t T), measured before
/// u(t) acts: y(t) depends on u(0) .. u(t-1) only.

#include <Eigen/Dense>

namespace flexarm {

/// Fewest samples an identification accepts: two halves of 100, each well above the 14 free
/// parameters of the grey-box model.
constexpr Eigen::Index kMinIdentificationSamples = 200;

struct IdentificationData {
  double T = 0.0;     ///< sample time [s]
  Eigen::VectorXd u;  ///< u(0) .. u(n-1) [V]
  Eigen::VectorXd y;  ///< theta_m(0) .. theta_m(n-1) [rad]

  Eigen::Index size() const noexcept { return y.size(); }

  /// Throws std::invalid_argument naming what is wrong: T not finite and > 0, u and y of
  /// different lengths, fewer than `min_samples` samples, a value that is not finite (with
  /// its index).
  void validate(Eigen::Index min_samples = kMinIdentificationSamples) const;
};

struct PreparedData {
  IdentificationData estimation;  ///< samples 0 .. n/2 - 1
  IdentificationData validation;  ///< samples n/2 .. n - 1 (one more when n is odd)
  double u_mean = 0.0;            ///< removed from u [V]
  double y_mean = 0.0;            ///< removed from y [rad]
};

/// Removes the means of u and y over the whole record (when `remove_means`) and splits it in
/// halves. Throws what data.validate() throws.
///
/// Why removing the mean of u is harmless for this plant: its free integrator turns an input
/// offset into a ramp of theta_m, so the grey-box model carries an input offset d (its input is
/// u + d) that absorbs the removed mean and any offset of the rig's amplifier; the mean of y is
/// absorbed by the estimated initial state.
PreparedData prepareIdentificationData(const IdentificationData& data, bool remove_means = true);

}  // namespace flexarm
