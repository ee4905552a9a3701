#include "identification/model_validation.hpp"

#include <cmath>
#include <complex>
#include <sstream>
#include <stdexcept>

#include "model/discretize.hpp"

namespace flexarm {
namespace {

constexpr double kPi = 3.14159265358979323846;

DiscreteModel zoh(const FlexibleJointParams& params, double T) {
  const FlexibleJointModel m = flexibleJointModel(params);
  return c2dZoh(m.A, m.B, T);
}

Eigen::VectorXd unwrapDegrees(const Eigen::VectorXd& phase_rad) {
  Eigen::VectorXd out(phase_rad.size());
  double offset = 0.0;
  for (Eigen::Index i = 0; i < phase_rad.size(); ++i) {
    if (i > 0) {
      const double jump = phase_rad(i) + offset - out(i - 1) * kPi / 180.0;
      offset -= 2.0 * kPi * std::round(jump / (2.0 * kPi));
    }
    out(i) = (phase_rad(i) + offset) * 180.0 / kPi;
  }
  return out;
}

void finish(CorrelationTest& t) {
  t.outside = 0;
  t.max_abs = 0.0;
  for (Eigen::Index i = 0; i < t.correlation.size(); ++i) {
    const double a = std::abs(t.correlation(i));
    t.max_abs = std::max(t.max_abs, a);
    if (a > t.bound) ++t.outside;
  }
  t.passed = t.outside == 0;
}

void checkLags(const char* what, int min_lag, int max_lag, Eigen::Index n, double z) {
  if (max_lag < min_lag || max_lag >= n || !(z > 0.0) || !std::isfinite(z)) {
    std::ostringstream msg;
    msg << what << ": need " << min_lag << " <= max_lag < N = " << n << " and z > 0, got max_lag "
        << max_lag << ", z " << z;
    throw std::invalid_argument(msg.str());
  }
}

}  // namespace

Eigen::VectorXd simulateMotorAngle(const FlexibleJointParams& params, double T,
                                   const Eigen::Ref<const Eigen::VectorXd>& u, double input_offset,
                                   const Eigen::Vector4d& x0) {
  const DiscreteModel d = zoh(params, T);
  const Eigen::Matrix4d Ad = d.Ad;
  const Eigen::Vector4d Bd = d.Bd.col(0);
  Eigen::VectorXd y(u.size());
  Eigen::Vector4d x = x0;
  for (Eigen::Index t = 0; t < u.size(); ++t) {
    y(t) = x(2);
    x = Ad * x + Bd * (u(t) + input_offset);
  }
  return y;
}

double fitPercent(const Eigen::Ref<const Eigen::VectorXd>& y,
                  const Eigen::Ref<const Eigen::VectorXd>& y_hat) {
  if (y.size() != y_hat.size() || y.size() == 0) {
    std::ostringstream msg;
    msg << "fitPercent: y and y_hat must have the same, non-zero size, got " << y.size() << " and "
        << y_hat.size();
    throw std::invalid_argument(msg.str());
  }
  const double spread = (y.array() - y.mean()).matrix().norm();
  if (!(spread > 0.0)) throw std::invalid_argument("fitPercent: y is constant");
  return 100.0 * (1.0 - (y - y_hat).norm() / spread);
}

SimulationFit simulationFit(const FlexibleJointParams& params, double input_offset,
                            const IdentificationData& data) {
  data.validate(1);
  const DiscreteModel d = zoh(params, data.T);
  const Eigen::Matrix4d Ad = d.Ad;
  const Eigen::Index n = data.size();
  // y_hat = O x0 + y_u, O(t, :) = C Ad^t.
  const Eigen::VectorXd y_u = simulateMotorAngle(params, data.T, data.u, input_offset,
                                                 Eigen::Vector4d::Zero());
  Eigen::MatrixXd O(n, 4);
  Eigen::RowVector4d c(0.0, 0.0, 1.0, 0.0);
  for (Eigen::Index t = 0; t < n; ++t) {
    O.row(t) = c;
    c = c * Ad;
  }
  const Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(O);
  if (cod.info() != Eigen::Success)
    throw std::runtime_error("simulationFit: the initial-state least squares failed");
  SimulationFit fit;
  fit.x0 = cod.solve(data.y - y_u);
  fit.simulated = O * fit.x0 + y_u;
  fit.fit_percent = fitPercent(data.y, fit.simulated);
  return fit;
}

CorrelationTest whitenessTest(const Eigen::Ref<const Eigen::VectorXd>& e, int max_lag, double z) {
  const Eigen::Index n = e.size();
  checkLags("whitenessTest", 1, max_lag, n, z);
  const double r0 = e.squaredNorm();
  if (!(r0 > 0.0)) throw std::invalid_argument("whitenessTest: the residuals are all zero");
  CorrelationTest t;
  t.first_lag = 1;
  t.bound = z / std::sqrt(static_cast<double>(n));
  t.correlation.resize(max_lag);
  for (int tau = 1; tau <= max_lag; ++tau)
    t.correlation(tau - 1) = e.tail(n - tau).dot(e.head(n - tau)) / r0;
  finish(t);
  return t;
}

CorrelationTest inputResidualTest(const Eigen::Ref<const Eigen::VectorXd>& u,
                                  const Eigen::Ref<const Eigen::VectorXd>& e, int max_lag,
                                  double z) {
  const Eigen::Index n = e.size();
  if (u.size() != n) {
    std::ostringstream msg;
    msg << "inputResidualTest: u has " << u.size() << " samples, e " << n;
    throw std::invalid_argument(msg.str());
  }
  checkLags("inputResidualTest", 0, max_lag, n, z);
  const double norm = std::sqrt(e.squaredNorm() * u.squaredNorm());
  if (!(norm > 0.0)) throw std::invalid_argument("inputResidualTest: u or the residuals are all zero");
  CorrelationTest t;
  t.first_lag = 0;
  t.bound = z / std::sqrt(static_cast<double>(n));
  t.correlation.resize(max_lag + 1);
  for (int tau = 0; tau <= max_lag; ++tau)
    t.correlation(tau) = e.tail(n - tau).dot(u.head(n - tau)) / norm;
  finish(t);
  return t;
}

BodeData bodeData(const FlexibleJointParams& params, double T,
                  const Eigen::Ref<const Eigen::VectorXd>& omega) {
  const DiscreteModel d = zoh(params, T);
  for (Eigen::Index i = 0; i < omega.size(); ++i) {
    const bool ok = omega(i) > 0.0 && omega(i) <= kPi / T * (1.0 + 1e-12) &&
                    (i == 0 || omega(i) > omega(i - 1));
    if (!ok) {
      std::ostringstream msg;
      msg << "bodeData: omega must increase within (0, pi/T = " << kPi / T << "], got omega("
          << i << ") = " << omega(i);
      throw std::invalid_argument(msg.str());
    }
  }
  const Eigen::Matrix4cd Ad = d.Ad.cast<std::complex<double>>();
  const Eigen::Vector4cd Bd = d.Bd.col(0).cast<std::complex<double>>();
  const Eigen::Index n = omega.size();
  BodeData b;
  b.omega = omega;
  b.magnitude_motor.resize(n);
  b.magnitude_arm.resize(n);
  Eigen::VectorXd ph_m(n), ph_a(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::complex<double> z = std::polar(1.0, omega(i) * T);
    const Eigen::Matrix4cd M = z * Eigen::Matrix4cd::Identity() - Ad;
    const Eigen::FullPivLU<Eigen::Matrix4cd> lu(M);
    if (!lu.isInvertible()) {
      std::ostringstream msg;
      msg << "bodeData: zI - Ad is singular at omega = " << omega(i);
      throw std::runtime_error(msg.str());
    }
    const Eigen::Vector4cd g = lu.solve(Bd);
    b.magnitude_motor(i) = std::abs(g(2));
    b.magnitude_arm(i) = std::abs(g(0));
    ph_m(i) = std::arg(g(2));
    ph_a(i) = std::arg(g(0));
  }
  b.phase_motor = unwrapDegrees(ph_m);
  b.phase_arm = unwrapDegrees(ph_a);
  return b;
}

Eigen::VectorXd logFrequencyGrid(double lo, double hi, int points) {
  if (!(lo > 0.0) || !(hi > lo) || !std::isfinite(hi) || points < 2) {
    std::ostringstream msg;
    msg << "logFrequencyGrid: need 0 < lo < hi and points >= 2, got " << lo << ", " << hi << ", "
        << points;
    throw std::invalid_argument(msg.str());
  }
  Eigen::VectorXd w(points);
  const double a = std::log10(lo), b = std::log10(hi);
  for (int i = 0; i < points; ++i) w(i) = std::pow(10.0, a + (b - a) * i / (points - 1));
  w(points - 1) = hi;
  return w;
}

}  // namespace flexarm
