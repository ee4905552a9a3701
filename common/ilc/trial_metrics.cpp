#include "ilc/trial_metrics.hpp"

#include <cmath>
#include <limits>

namespace flexarm {

TrialErrors trialErrors(const Eigen::Ref<const Eigen::VectorXd>& ref,
                        const Eigen::Ref<const Eigen::VectorXd>& y) noexcept {
  TrialErrors out;
  const Eigen::Index n = ref.size() - 1;
  if (n < 1 || y.size() != ref.size() || !ref.allFinite() || !y.allFinite()) {
    out.max_abs = out.rms = std::numeric_limits<double>::quiet_NaN();
    return out;
  }
  const Eigen::VectorXd e = ref.tail(n) - y.tail(n);
  Eigen::Index at = 0;
  out.max_abs = e.cwiseAbs().maxCoeff(&at);
  out.argmax = static_cast<int>(at + 1);
  out.rms = std::sqrt(e.squaredNorm() / static_cast<double>(n));
  return out;
}

}  // namespace flexarm
