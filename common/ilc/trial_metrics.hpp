#pragma once
/// @file
/// The error measures of one trial, as the report states them: e(t) = r(t) - y(t) over the
/// samples the ILC acts on, t = 1 .. N (y(0) = r(0) = 0 always).

#include <Eigen/Dense>

namespace flexarm {

struct TrialErrors {
  double max_abs = 0.0;  ///< max_{t=1..N} |e(t)|
  double rms = 0.0;      ///< sqrt(mean_{t=1..N} e(t)^2)
  int argmax = 0;        ///< the t of max_abs
};

/// Sizes: ref and y both N + 1 (N >= 1). Returns NaN measures if sizes differ or a value is
/// not finite; never throws.
TrialErrors trialErrors(const Eigen::Ref<const Eigen::VectorXd>& ref,
                        const Eigen::Ref<const Eigen::VectorXd>& y) noexcept;

}  // namespace flexarm
