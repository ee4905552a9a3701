#include "estimation/arm_angle_estimator.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "control/lqr.hpp"
#include "model/discretize.hpp"

namespace flexarm {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool finite(const ArmSensorReading& s) {
  return std::isfinite(s.theta_m) && std::isfinite(s.arm_acc);
}

}  // namespace

void ArmEstimatorParams::validate() const {
  const std::pair<const char*, double> positive[] = {{"Ja", Ja}, {"k", k},   {"r", r},
                                                     {"T", T},   {"R1", R1}, {"R2", R2}};
  for (const auto& [name, v] : positive) {
    if (!std::isfinite(v) || v <= 0.0) {
      std::ostringstream msg;
      msg << "ArmEstimatorParams: " << name << " must be finite and > 0, got " << v;
      throw std::invalid_argument(msg.str());
    }
  }
  if (!std::isfinite(fa) || fa < 0.0) {
    std::ostringstream msg;
    msg << "ArmEstimatorParams: fa must be finite and >= 0, got " << fa;
    throw std::invalid_argument(msg.str());
  }
}

AccelerometerEstimator::AccelerometerEstimator(const ArmEstimatorParams& p) {
  p.validate();
  inv_r_ = 1.0 / p.r;
  ja_over_k_ = p.Ja / p.k;
}

double AccelerometerEstimator::step(const ArmSensorReading& s) noexcept {
  if (!finite(s)) return kNaN;
  return s.theta_m * inv_r_ - ja_over_k_ * s.arm_acc;  // eq. (10)
}

ArmSubModel armSubModel(const ArmEstimatorParams& p) {
  p.validate();
  // (7): d/dt [th_a, dth_a] = [[0, 1], [-k/Ja, -fa/Ja]] xa + [0, k/Ja] th_k
  Eigen::Matrix2d A;
  A << 0.0, 1.0, -p.k / p.Ja, -p.fa / p.Ja;
  const Eigen::Vector2d B(0.0, p.k / p.Ja);
  const DiscreteModel d = c2dZoh(A, B, p.T);
  ArmSubModel m;
  m.F = d.Ad;
  m.G = d.Bd.col(0);
  m.H = A.row(1);
  m.D = B(1);
  return m;
}

KalmanArmEstimator::KalmanArmEstimator(const ArmEstimatorParams& p) : m_(armSubModel(p)) {
  inv_r_ = 1.0 / p.r;
  // Process noise: a torque on the arm, white per sample, entering the rate: w = [0, 1/Ja] tau.
  const Eigen::Vector2d g(0.0, 1.0 / p.Ja);
  const Eigen::Matrix2d Qn = p.R1 * g * g.transpose() * p.T * p.T;
  const Eigen::Matrix<double, 1, 1> Rn = Eigen::Matrix<double, 1, 1>::Constant(p.R2);
  const KalmanResult kf = kalmanGains(m_.F, m_.H, Qn, Rn);
  M_ = kf.M;
  xpred_.setZero();
}

void KalmanArmEstimator::reset() noexcept { xpred_.setZero(); }

double KalmanArmEstimator::step(const ArmSensorReading& s) noexcept {
  if (!finite(s)) return kNaN;
  const double theta_k = s.theta_m * inv_r_;
  // Measurement update: xa(t|t) = xa(t|t-1) + M (y - H xa(t|t-1) - D th_k).
  const double innovation = s.arm_acc - m_.H.dot(xpred_) - m_.D * theta_k;
  const Eigen::Vector2d xfilt = xpred_ + M_ * innovation;
  // Time update with th_k held over the sample.
  xpred_ = m_.F * xfilt + m_.G * theta_k;
  return xfilt(0);
}

ModelArmEstimator::ModelArmEstimator(const ArmEstimatorParams& p) : m_(armSubModel(p)) {
  inv_r_ = 1.0 / p.r;
  x_.setZero();
}

double ModelArmEstimator::step(const ArmSensorReading& s) noexcept {
  if (!std::isfinite(s.theta_m)) return kNaN;
  const double out = x_(0);
  x_ = m_.F * x_ + m_.G * (s.theta_m * inv_r_);
  return out;
}

double EncoderPassThrough::step(const ArmSensorReading& s) noexcept {
  return std::isfinite(s.theta_a_encoder) ? s.theta_a_encoder : kNaN;
}

std::unique_ptr<ArmAngleEstimator> makeArmAngleEstimator(const std::string& kind,
                                                         const ArmEstimatorParams& p) {
  if (kind == "accelerometer") return std::make_unique<AccelerometerEstimator>(p);
  if (kind == "kalman") return std::make_unique<KalmanArmEstimator>(p);
  if (kind == "model") return std::make_unique<ModelArmEstimator>(p);
  if (kind == "encoder") return std::make_unique<EncoderPassThrough>();
  throw std::invalid_argument("estimator.kind must be accelerometer, kalman, model or encoder, got '" +
                              kind + "'");
}

}  // namespace flexarm
