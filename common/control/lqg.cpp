#include "control/lqg.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "control/lqr.hpp"
#include "model/discretize.hpp"

namespace flexarm {
namespace {

void requireNonNegative(const char* name, double v) {
  if (!std::isfinite(v) || v < 0.0) {
    std::ostringstream msg;
    msg << "designLqg: " << name << " must be finite and >= 0, got " << v;
    throw std::invalid_argument(msg.str());
  }
}

}  // namespace

LqgDesign designLqg(const FlexibleJointParams& params, double T, const LqgWeights& w) {
  const FlexibleJointModel cont = flexibleJointModel(params);
  for (int i = 0; i < 4; ++i) requireNonNegative("Q", w.Q(i));
  requireNonNegative("sigma_motor_input", w.sigma_motor_input);
  requireNonNegative("sigma_arm_torque", w.sigma_arm_torque);
  if (!std::isfinite(w.R) || w.R <= 0.0) {
    std::ostringstream msg;
    msg << "designLqg: R must be finite and > 0, got " << w.R;
    throw std::invalid_argument(msg.str());
  }
  if (!std::isfinite(w.sigma_measurement) || w.sigma_measurement <= 0.0) {
    std::ostringstream msg;
    msg << "designLqg: sigma_measurement must be finite and > 0, got " << w.sigma_measurement;
    throw std::invalid_argument(msg.str());
  }

  Eigen::Matrix<double, 4, 2> G;
  G.col(0) = cont.B;
  G.col(1) = armTorqueInput(params);
  const DiscreteModel d = c2dZoh(cont.A, G, T);

  LqgDesign out;
  out.Ad = d.Ad;
  out.Bd = d.Bd.col(0);
  out.C = cont.C_motor;
  out.r = params.r;
  out.observer_sees_ilc = w.observer_sees_ilc;

  const Eigen::Matrix4d Q = w.Q.asDiagonal();
  const Eigen::Matrix<double, 1, 1> R = Eigen::Matrix<double, 1, 1>::Constant(w.R);
  const LqrResult lqr = dlqr(out.Ad, out.Bd, Q, R);
  out.K = lqr.K;
  out.controller_poles = lqr.closed_loop_poles;
  out.Nbar = out.K.dot(Eigen::Vector4d(1.0 / params.r, 0.0, 1.0, 0.0));

  const Eigen::Vector2d var(w.sigma_motor_input * w.sigma_motor_input,
                            w.sigma_arm_torque * w.sigma_arm_torque);
  const Eigen::Matrix4d Qn = d.Bd * var.asDiagonal() * d.Bd.transpose();
  const Eigen::Matrix<double, 1, 1> Rn =
      Eigen::Matrix<double, 1, 1>::Constant(w.sigma_measurement * w.sigma_measurement);
  const KalmanResult kf = kalmanGains(out.Ad, out.C, Qn, Rn);
  out.L = kf.L;
  out.M = kf.M;
  out.observer_poles = kf.observer_poles;
  return out;
}

LqgController::LqgController(const LqgDesign& design) : design_(design) {
  if (!design.Ad.allFinite() || !design.Bd.allFinite() || !design.K.allFinite() ||
      !design.L.allFinite() || !std::isfinite(design.Nbar))
    throw std::invalid_argument("LqgController: the design has non-finite entries");
}

LqgController::Step LqgController::step(double theta_m, double ref, double u_ilc) noexcept {
  Step s;
  if (!std::isfinite(theta_m) || !std::isfinite(ref) || !std::isfinite(u_ilc)) return s;
  const LqgDesign& d = design_;
  s.u_fb = -d.K.dot(xhat_) + d.Nbar * d.r * ref;
  const double u_obs = s.u_fb + (d.observer_sees_ilc ? u_ilc : 0.0);
  const double innovation = theta_m - d.C.dot(xhat_);
  xhat_ = d.Ad * xhat_ + d.Bd * u_obs + d.L * innovation;
  s.ok = true;
  return s;
}

}  // namespace flexarm
