#include "ilc/gradient_ilc.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "ilc/matrix_free_analysis.hpp"

namespace flexarm {

using Eigen::VectorXd;

namespace {

VectorXd checkedWeights(const VectorXd& w, int N, double fallback, const char* name) {
  if (w.size() == 0) return VectorXd::Constant(N, fallback);
  std::ostringstream msg;
  if (w.size() != N) {
    msg << "GradientIlc: " << name << " has " << w.size() << " entries, the trial " << N
        << " samples";
  } else if (!w.allFinite() || w.minCoeff() < 0.0) {
    msg << "GradientIlc: " << name << " must be finite and >= 0, its smallest entry is "
        << w.minCoeff();
  }
  if (!msg.str().empty()) throw std::invalid_argument(msg.str());
  return w;
}

}  // namespace

GradientIlc::GradientIlc(TrialChannel channel, const IlcWeights& weights,
                         const GradientIlcSettings& settings)
    : channel_(std::move(channel)) {
  const int N = channel_.samples();
  std::ostringstream msg;
  if (channel_.inputs() != 1 || channel_.outputs() != 1) {
    msg << "GradientIlc: the channel must have one input and one output, got " << channel_.inputs()
        << " and " << channel_.outputs();
  } else if (!std::isfinite(settings.step) || settings.step < 0.0) {
    msg << "GradientIlc: step must be finite and >= 0 (0: automatic), got " << settings.step;
  } else if (!std::isfinite(settings.rho)) {
    msg << "GradientIlc: rho must be finite (< 0: the criterion's Wu), got " << settings.rho;
  } else if (!std::isfinite(weights.rho) || weights.rho < 0.0) {
    msg << "GradientIlc: rho must be finite and >= 0, got " << weights.rho;
  }
  if (!msg.str().empty()) throw std::invalid_argument(msg.str());
  we_ = checkedWeights(weights.we, N, 1.0, "we");
  wu_ = settings.rho >= 0.0 ? VectorXd::Constant(N, settings.rho)
                            : checkedWeights(weights.wu, N, weights.rho, "wu");

  const LinearOperator hessian = [this](const VectorXd& x) -> VectorXd {
    VectorXd y = channel_.applyTuTranspose(we_.cwiseProduct(channel_.applyTu(x)));
    y += wu_.cwiseProduct(x);
    return y;
  };
  KrylovOptions krylov;
  krylov.dimension = 30;
  krylov.max_restarts = 8;
  lambda_max_ = spectralRadiusEstimate(hessian, N, krylov);
  if (!std::isfinite(lambda_max_) || lambda_max_ <= 0.0) {
    std::ostringstream m;
    m << "GradientIlc: lambda_max(Tu^T We Tu + Wu) estimated as " << lambda_max_
      << " (need > 0: the weights or the channel are zero)";
    throw std::runtime_error(m.str());
  }
  beta_ = settings.step > 0.0 ? settings.step : 1.0 / lambda_max_;
}

VectorXd GradientIlc::update(const Eigen::Ref<const VectorXd>& U,
                             const Eigen::Ref<const VectorXd>& E) const {
  const Eigen::Index N = channel_.samples();
  if (U.size() != N || E.size() != N) return {};
  VectorXd next = channel_.applyTuTranspose(we_.cwiseProduct(E));
  next -= wu_.cwiseProduct(U);
  next *= beta_;
  next += U;
  return next;
}

void GradientIlc::updateAdjoint(const Eigen::Ref<const VectorXd>& y, VectorXd& qt_y,
                                VectorXd& rt_y) const {
  qt_y.resize(0);
  rt_y.resize(0);
  if (y.size() != channel_.samples()) return;
  qt_y = y - beta_ * wu_.cwiseProduct(y);
  rt_y = beta_ * we_.cwiseProduct(channel_.applyTu(y));
}

std::size_t GradientIlc::memoryBytes() const noexcept {
  const auto doubles = [](const Eigen::MatrixXd& m) {
    return static_cast<std::size_t>(m.size()) * sizeof(double);
  };
  // The channel keeps A, Bu, C and their transposes (and Br, not used here).
  return sizeof(*this) +
         2 * (doubles(channel_.A()) + doubles(channel_.Bu()) + doubles(channel_.C())) +
         static_cast<std::size_t>(we_.size() + wu_.size()) * sizeof(double);
}

}  // namespace flexarm
