#include "identification/identification_data.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace flexarm {

void IdentificationData::validate(Eigen::Index min_samples) const {
  std::ostringstream msg;
  msg.precision(17);
  if (!std::isfinite(T) || T <= 0.0) {
    msg << "identification data: sample time T must be finite and > 0, got " << T;
    throw std::invalid_argument(msg.str());
  }
  if (u.size() != y.size()) {
    msg << "identification data: u has " << u.size() << " samples and theta_m " << y.size();
    throw std::invalid_argument(msg.str());
  }
  if (y.size() < min_samples) {
    msg << "identification data: " << y.size() << " samples, at least " << min_samples
        << " needed";
    throw std::invalid_argument(msg.str());
  }
  for (Eigen::Index t = 0; t < y.size(); ++t) {
    if (!std::isfinite(u(t)) || !std::isfinite(y(t))) {
      msg << "identification data: sample " << t << " is not finite (u = " << u(t)
          << ", theta_m = " << y(t) << ")";
      throw std::invalid_argument(msg.str());
    }
  }
}

PreparedData prepareIdentificationData(const IdentificationData& data, bool remove_means) {
  data.validate();
  PreparedData p;
  if (remove_means) {
    p.u_mean = data.u.mean();
    p.y_mean = data.y.mean();
  }
  const Eigen::Index n = data.size();
  const Eigen::Index half = n / 2;
  auto part = [&](Eigen::Index start, Eigen::Index length) {
    IdentificationData d;
    d.T = data.T;
    d.u = data.u.segment(start, length).array() - p.u_mean;
    d.y = data.y.segment(start, length).array() - p.y_mean;
    return d;
  };
  p.estimation = part(0, half);
  p.validation = part(half, n - half);
  return p;
}

}  // namespace flexarm
