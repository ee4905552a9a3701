#include "model/rig_simulator.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "model/discretize.hpp"

namespace flexarm {
namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;

[[noreturn]] void fail(const std::string& field, const std::string& rule, double value) {
  std::ostringstream msg;
  msg.precision(17);
  msg << "RigSimulator: " << field << " must be " << rule << ", got " << value;
  throw std::invalid_argument(msg.str());
}

void validate(const SimulatorSettings& s, double T) {
  if (!std::isfinite(T) || T <= 0.0) fail("T", "finite and > 0", T);
  const FlexibleJointParams& p = s.plant;
  const std::pair<const char*, double> params[] = {
      {"Ja", p.Ja}, {"k", p.k}, {"b", p.b}, {"f", p.f}, {"ktau", p.ktau}, {"Jm", p.Jm}, {"r", p.r}};
  for (const auto& [name, value] : params)
    if (!std::isfinite(value) || value <= 0.0)
      fail(std::string("plant.") + name, "finite and > 0", value);
  if (s.motor_counts_per_rev <= 0) fail("motor_counts_per_rev", "> 0", s.motor_counts_per_rev);
  if (s.arm_counts_per_rev <= 0) fail("arm_counts_per_rev", "> 0", s.arm_counts_per_rev);
  if (!std::isfinite(s.accel_noise_std) || s.accel_noise_std < 0.0)
    fail("accel_noise_std", "finite and >= 0", s.accel_noise_std);
  if (!std::isfinite(s.accel_bias)) fail("accel_bias", "finite", s.accel_bias);
  if (!std::isfinite(s.u_max) || s.u_max <= 0.0) fail("u_max", "finite and > 0", s.u_max);
  if (!std::isfinite(s.coulomb_friction) || s.coulomb_friction < 0.0)
    fail("coulomb_friction", "finite and >= 0", s.coulomb_friction);
}

}  // namespace

double quantizeAngle(double angle, int counts_per_rev) noexcept {
  const double q = kTwoPi / static_cast<double>(counts_per_rev);
  return std::round(angle / q) * q;
}

RigSimulator::RigSimulator(const SimulatorSettings& settings, double T)
    : settings_(settings), T_(T) {
  validate(settings_, T_);
  model_ = flexibleJointModel(settings_.plant);
  const DiscreteModel d = c2dZoh(model_.A, model_.B, T_);
  Ad_ = d.Ad;
  Bd_ = d.Bd.col(0);

  friction_active_ = settings_.imperfections && settings_.coulomb_friction > 0.0;
  if (friction_active_) {
    friction_accel_ = settings_.coulomb_friction / settings_.plant.Jm;
    const Eigen::EigenSolver<Eigen::Matrix4d> eig(model_.A, false);
    if (eig.info() != Eigen::Success)
      throw std::runtime_error("RigSimulator: eigenvalues of A did not converge");
    const double rho = eig.eigenvalues().cwiseAbs().maxCoeff();
    // The smoothed friction contributes d/dw [-(Fc/Jm) tanh(w/eps)] = -(Fc/Jm)/eps at w = 0.
    const double stiffness = rho + friction_accel_ / kFrictionRateScale;
    const double n = std::ceil(T_ * stiffness / kStepBound);
    substeps_ = std::max(kMinSubsteps, static_cast<int>(std::min(n, 1e6)));
  }
  reset(0);
}

void RigSimulator::reset(int trial) {
  trial_ = trial;
  x_.setZero();
  const std::uint64_t seed = settings_.seed;
  const auto trial_bits = static_cast<std::uint64_t>(static_cast<std::int64_t>(trial));
  // A fixed tag word keeps these streams apart from any other use of the same seed.
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    static_cast<std::uint32_t>(trial_bits),
                    static_cast<std::uint32_t>(trial_bits >> 32), std::uint32_t{0x52494753u}};
  rng_.seed(seq);
  has_spare_normal_ = false;
  spare_normal_ = 0.0;
}

double RigSimulator::standardNormal() {
  if (has_spare_normal_) {
    has_spare_normal_ = false;
    return spare_normal_;
  }
  // u1 in (0, 1], u2 in [0, 1): 53-bit uniforms from the top bits of the engine's output.
  constexpr double kScale = 1.0 / 9007199254740992.0;  // 2^-53
  const double u1 = (static_cast<double>(rng_() >> 11) + 1.0) * kScale;
  const double u2 = static_cast<double>(rng_() >> 11) * kScale;
  const double radius = std::sqrt(-2.0 * std::log(u1));
  const double angle = kTwoPi * u2;
  spare_normal_ = radius * std::sin(angle);
  has_spare_normal_ = true;
  return radius * std::cos(angle);
}

RigMeasurement RigSimulator::measure() {
  RigMeasurement m;
  const double true_acc = model_.C_arm_acc.dot(x_);
  if (!settings_.imperfections) {
    m.theta_m = x_(2);
    m.theta_a_encoder = x_(0);
    m.arm_acc = true_acc;
    return m;
  }
  m.theta_m = quantizeAngle(x_(2), settings_.motor_counts_per_rev);
  m.theta_a_encoder = quantizeAngle(x_(0), settings_.arm_counts_per_rev);
  m.arm_acc = true_acc + settings_.accel_bias + settings_.accel_noise_std * standardNormal();
  return m;
}

Eigen::Vector4d RigSimulator::derivative(const Eigen::Vector4d& x, double u) const noexcept {
  Eigen::Vector4d dx = model_.A * x + model_.B * u;
  dx(3) -= friction_accel_ * std::tanh(x(3) / kFrictionRateScale);
  return dx;
}

double RigSimulator::apply(double u) {
  if (!std::isfinite(u)) fail("u", "finite", u);
  const double ua = settings_.imperfections ? std::clamp(u, -settings_.u_max, settings_.u_max) : u;
  if (!friction_active_) {
    x_ = Ad_ * x_ + Bd_ * ua;
    return ua;
  }
  const double h = T_ / static_cast<double>(substeps_);
  Eigen::Vector4d x = x_;
  for (int i = 0; i < substeps_; ++i) {
    const Eigen::Vector4d k1 = derivative(x, ua);
    const Eigen::Vector4d k2 = derivative(x + 0.5 * h * k1, ua);
    const Eigen::Vector4d k3 = derivative(x + 0.5 * h * k2, ua);
    const Eigen::Vector4d k4 = derivative(x + h * k3, ua);
    x += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  x_ = x;
  return ua;
}

void RigSimulator::setState(const Eigen::Vector4d& x) {
  for (int i = 0; i < 4; ++i)
    if (!std::isfinite(x(i))) fail("state(" + std::to_string(i) + ")", "finite", x(i));
  x_ = x;
}

}  // namespace flexarm
