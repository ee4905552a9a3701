#include "ilc/heuristic_ilc.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace flexarm {

namespace {

std::vector<FilterSection> checkedFilter(int N, double sample_time, const HeuristicIlcSettings& s) {
  std::ostringstream msg;
  if (N < 1) {
    msg << "HeuristicIlc: N must be >= 1, got " << N;
  } else if (!std::isfinite(s.gain) || s.gain <= 0.0) {
    msg << "HeuristicIlc: gain must be finite and > 0, got " << s.gain;
  } else if (s.lead < 0 || s.lead > N - 1) {
    msg << "HeuristicIlc: lead must be 0 .. N - 1 = " << N - 1 << " samples, got " << s.lead;
  }
  if (!msg.str().empty()) throw std::invalid_argument(msg.str());
  return butterworthLowPass(s.filter_order, s.cutoff_hz, sample_time);
}

}  // namespace

HeuristicIlc::HeuristicIlc(int N, double sample_time, const HeuristicIlcSettings& settings)
    : N_(N), settings_(settings), sections_(checkedFilter(N, sample_time, settings)) {}

Eigen::VectorXd HeuristicIlc::update(const Eigen::Ref<const Eigen::VectorXd>& U,
                                     const Eigen::Ref<const Eigen::VectorXd>& E) const {
  if (U.size() != N_ || E.size() != N_) return {};
  const Eigen::Index d = settings_.lead;
  Eigen::VectorXd v = U;
  v.head(N_ - d) += settings_.gain * E.tail(N_ - d);  // v(t) += gamma E(t + delta)
  filterZeroPhaseInPlace(sections_, v);
  return v;
}

void HeuristicIlc::updateAdjoint(const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::VectorXd& qt_y,
                                 Eigen::VectorXd& rt_y) const {
  qt_y.resize(0);
  rt_y.resize(0);
  if (y.size() != N_) return;
  qt_y = filterZeroPhase(sections_, y);
  const Eigen::Index d = settings_.lead;
  rt_y = Eigen::VectorXd::Zero(N_);
  rt_y.tail(N_ - d) = settings_.gain * qt_y.head(N_ - d);  // (S^T w)(t) = w(t - delta)
}

}  // namespace flexarm
