#include "ilc/model_free_ilc.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace flexarm {
namespace {

void require(bool ok, const char* name, double value, const char* what) {
  if (ok) return;
  std::ostringstream msg;
  msg.precision(17);
  msg << "ModelFreeIlc: " << name << " = " << value << ": " << what;
  throw std::invalid_argument(msg.str());
}

}  // namespace

ModelFreeIlc::ModelFreeIlc(int samples, const ModelFreeIlcSettings& settings, Eigen::VectorXd we)
    : N_(samples), s_(settings), we_(std::move(we)) {
  require(samples >= 1, "samples", samples, "must be >= 1");
  require(std::isfinite(s_.step) && s_.step > 0.0, "step", s_.step, "must be finite and > 0");
  require(std::isfinite(s_.probe) && s_.probe > 0.0, "probe", s_.probe, "must be finite and > 0");
  require(std::isfinite(s_.rho) && s_.rho >= 0.0, "rho", s_.rho, "must be finite and >= 0");
  if (we_.size() != 0) {
    require(we_.size() == N_, "we.size", static_cast<double>(we_.size()),
            ("must be N = " + std::to_string(N_) + " or 0").c_str());
    for (Eigen::Index t = 0; t < we_.size(); ++t) {
      if (!std::isfinite(we_(t)) || we_(t) < 0.0) {
        const std::string name = "we[" + std::to_string(t) + "]";
        require(false, name.c_str(), we_(t), "must be finite and >= 0");
      }
    }
  }
}

double ModelFreeIlc::probeScale(const Eigen::Ref<const Eigen::VectorXd>& E) const noexcept {
  if (E.size() != N_) return std::numeric_limits<double>::quiet_NaN();
  const double peak =
      we_.size() == 0 ? E.cwiseAbs().maxCoeff() : we_.cwiseProduct(E).cwiseAbs().maxCoeff();
  return peak > 0.0 && std::isfinite(peak) ? s_.probe / peak : 1.0;
}

Eigen::VectorXd ModelFreeIlc::adjointInput(const TrialData& trial) const {
  if (trial.U.size() != N_ || trial.E.size() != N_) return {};
  const double alpha = probeScale(trial.E);
  Eigen::VectorXd out(N_);
  for (int t = 0; t < N_; ++t) {
    const int r = N_ - 1 - t;  // (J x)(t) = x(N - 1 - t)
    const double we = we_.size() == 0 ? 1.0 : we_(r);
    out(t) = trial.U(t) + alpha * we * trial.E(r);
  }
  return out;
}

Eigen::VectorXd ModelFreeIlc::measuredGradient(const TrialData& trial) const {
  if (trial.E.size() != N_ || trial.adjoint_E.size() != N_) return {};
  const double alpha = probeScale(trial.E);
  Eigen::VectorXd g(N_);
  for (int t = 0; t < N_; ++t) {
    const int r = N_ - 1 - t;
    g(t) = (trial.E(r) - trial.adjoint_E(r)) / alpha;
  }
  return g;
}

Eigen::VectorXd ModelFreeIlc::next(const TrialData& trial) const {
  if (trial.U.size() != N_) return {};
  Eigen::VectorXd g = measuredGradient(trial);
  if (g.size() != N_) return {};
  g -= s_.rho * trial.U;
  return trial.U + s_.step * g;
}

}  // namespace flexarm
