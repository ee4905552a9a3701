#include "identification/grey_box_pem.hpp"

#include <unsupported/Eigen/LevenbergMarquardt>
#include <unsupported/Eigen/MatrixFunctions>

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "control/lqr.hpp"
#include "model/discretize.hpp"

namespace flexarm {
namespace {

constexpr int kPhysical = 5;  // ln Ja, ln k, ln b, ln f, ln ktau
/// What a residual that cannot be computed (overflow, invalid parameters) is replaced by: the
/// minimiser sees a huge but finite cost and rejects the step.
constexpr double kHugeResidual = 1e100;

/// Offsets of the blocks of z (the public layout).
struct Layout {
  int eta = -1;  // first noise ratio, -1 without
  int x0 = 0;    // first x0 entry
  int d = 0;     // input offset
  int size = 0;
  explicit Layout(PemFocus focus) {
    const bool with_noise = focus == PemFocus::kPrediction;
    eta = with_noise ? kPhysical : -1;
    x0 = kPhysical + (with_noise ? 2 : 0);
    d = x0 + 4;
    size = d + 1;
  }
};

/// Step of the central differences of K(theta, eta).
constexpr double kGainStep = 1e-6;

/// ratio = floor + exp(eta) (grey_box_pem.hpp) and back.
double ratioOf(double eta) { return kNoiseRatioFloor + std::exp(eta); }
double etaOf(double ratio) { return std::log(ratio - kNoiseRatioFloor); }

/// theta_j dA/dtheta_j and theta_j dB/dtheta_j, j = Ja, k, b, f, ktau (A, B of
/// flexible_joint.cpp: row 1 is the arm equation divided by Ja, row 3 the motor equation
/// divided by Jm; each entry is a monomial in the parameters).
void logDerivatives(const FlexibleJointParams& p, std::array<Eigen::Matrix4d, kPhysical>& dA,
                    std::array<Eigen::Vector4d, kPhysical>& dB) {
  for (auto& m : dA) m.setZero();
  for (auto& v : dB) v.setZero();
  const double r = p.r;
  // Ja: every entry of row 1 is proportional to 1/Ja.
  dA[0](1, 0) = p.k / p.Ja;
  dA[0](1, 1) = p.b / p.Ja;
  dA[0](1, 2) = -p.k / (p.Ja * r);
  dA[0](1, 3) = -p.b / (p.Ja * r);
  // k: the entries linear in k.
  dA[1](1, 0) = -p.k / p.Ja;
  dA[1](1, 2) = p.k / (p.Ja * r);
  dA[1](3, 0) = p.k / (p.Jm * r);
  dA[1](3, 2) = -p.k / (p.Jm * r * r);
  // b: the entries linear in b (and b's part of A(3,3)).
  dA[2](1, 1) = -p.b / p.Ja;
  dA[2](1, 3) = p.b / (p.Ja * r);
  dA[2](3, 1) = p.b / (p.Jm * r);
  dA[2](3, 3) = -p.b / (p.Jm * r * r);
  // f: f's part of A(3,3).
  dA[3](3, 3) = -p.f / p.Jm;
  // ktau: B(3) = ktau / Jm.
  dB[4](3) = p.ktau / p.Jm;
}

struct Discretised {
  Eigen::Matrix4d Ad;
  Eigen::Vector4d Bd;
  std::array<Eigen::Matrix4d, kPhysical> dAd;
  std::array<Eigen::Vector4d, kPhysical> dBd;
};

/// [Ad, Bd] and, if asked, their derivatives over ln theta (Van Loan's block exponential).
Discretised discretise(const FlexibleJointParams& p, double T, bool derivatives) {
  const FlexibleJointModel m = flexibleJointModel(p);
  Discretised out;
  if (!derivatives) {
    const DiscreteModel d = c2dZoh(m.A, m.B, T);
    out.Ad = d.Ad;
    out.Bd = d.Bd.col(0);
    return out;
  }
  std::array<Eigen::Matrix4d, kPhysical> dA;
  std::array<Eigen::Vector4d, kPhysical> dB;
  logDerivatives(p, dA, dB);
  Eigen::Matrix<double, 5, 5> M = Eigen::Matrix<double, 5, 5>::Zero();
  M.topLeftCorner<4, 4>() = m.A * T;
  M.topRightCorner<4, 1>() = m.B * T;
  for (int j = 0; j < kPhysical; ++j) {
    Eigen::MatrixXd big = Eigen::MatrixXd::Zero(10, 10);
    big.topLeftCorner(5, 5) = M;
    big.bottomRightCorner(5, 5) = M;
    big.block(0, 5, 4, 4) = dA[j] * T;
    big.block(0, 9, 4, 1) = dB[j] * T;
    const Eigen::MatrixXd E = big.exp();
    if (j == 0) {
      out.Ad = E.topLeftCorner(4, 4);
      out.Bd = E.block(0, 4, 4, 1);
    }
    out.dAd[j] = E.block(0, 5, 4, 4);
    out.dBd[j] = E.block(0, 9, 4, 1);
  }
  return out;
}

void checkData(const IdentificationData& data) {
  if (data.u.size() != data.y.size()) {
    std::ostringstream msg;
    msg << "greyBoxPredictionErrors: u has " << data.u.size() << " samples, y " << data.y.size();
    throw std::invalid_argument(msg.str());
  }
  if (!std::isfinite(data.T) || data.T <= 0.0) {
    std::ostringstream msg;
    msg << "greyBoxPredictionErrors: sample time must be finite and > 0, got " << data.T;
    throw std::invalid_argument(msg.str());
  }
}

const char* statusText(Eigen::LevenbergMarquardtSpace::Status s) {
  using namespace Eigen::LevenbergMarquardtSpace;
  switch (s) {
    case RelativeReductionTooSmall:
      return "converged: relative reduction of the cost below the tolerance";
    case RelativeErrorTooSmall:
      return "converged: relative change of the parameters below the tolerance";
    case RelativeErrorAndReductionTooSmall:
      return "converged: relative reduction of the cost and change of the parameters below "
             "the tolerance";
    case CosinusTooSmall:
      return "converged: the residuals are orthogonal to the Jacobian";
    case FtolTooSmall:
      return "converged: no further reduction of the cost is possible at machine precision";
    case XtolTooSmall:
      return "converged: no further improvement of the parameters is possible at machine "
             "precision";
    case GtolTooSmall:
      return "converged: the gradient is zero at machine precision";
    case TooManyFunctionEvaluation:
      return "stopped: the evaluation limit was reached";
    case UserAsked:
      return "stopped: the Jacobian could not be computed";
    case ImproperInputParameters:
      return "improper input to the minimiser";
    case NotStarted:
    case Running:
      break;
  }
  return "unknown";
}

/// The Kalman predictor of the noise model of grey_box_pem.hpp, sigma_v = 1.
KalmanResult kalman(const FlexibleJointParams& p, double T, const NoiseRatios& noise) {
  for (const auto& [name, v] : {std::pair<const char*, double>{"input", noise.input},
                                {"arm", noise.arm}}) {
    if (!std::isfinite(v) || v <= 0.0) {
      std::ostringstream msg;
      msg << "innovationsGain: noise ratio " << name << " must be finite and > 0, got " << v;
      throw std::invalid_argument(msg.str());
    }
  }
  const FlexibleJointModel m = flexibleJointModel(p);
  Eigen::Matrix<double, 4, 3> inputs;
  inputs.col(0) = m.B;
  inputs.col(1) = armTorqueInput(p);
  inputs.col(2).setZero();
  const DiscreteModel d = c2dZoh(m.A, inputs.leftCols<2>(), T);
  const Eigen::Vector2d ratios(noise.input, noise.arm);
  const Eigen::MatrixXd Gd = d.Bd * ratios.asDiagonal();
  const Eigen::MatrixXd Qn = Gd * Gd.transpose();
  const Eigen::RowVector4d C(0.0, 0.0, 1.0, 0.0);
  return kalmanGains(d.Ad, C, Qn, Eigen::MatrixXd::Identity(1, 1));
}

/// eps and d eps/dp over the internal layout p = [ln theta (5), K (4, if k_columns), x0, d].
struct Sensitivities {
  Eigen::VectorXd eps;
  Eigen::MatrixXd J;
};

Sensitivities runPredictor(const FlexibleJointParams& params, const Eigen::Vector4d& K,
                           const Eigen::Vector4d& x0, double offset,
                           const IdentificationData& data, bool with_jacobian, bool k_columns) {
  const Discretised d = discretise(params, data.T, with_jacobian);
  // F = Ad - K C with C = e3^T: only column 2 changes.
  Eigen::Matrix4d F = d.Ad;
  F.col(2) -= K;
  const Eigen::Index n = data.size();
  Sensitivities out;
  out.eps.resize(n);
  Eigen::Vector4d x = x0;
  if (!with_jacobian) {
    for (Eigen::Index t = 0; t < n; ++t) {
      const double eps = data.y(t) - x(2);
      out.eps(t) = eps;
      x = d.Ad * x + d.Bd * (data.u(t) + offset) + K * eps;
    }
    return out;
  }
  const int k0 = k_columns ? kPhysical : -1;
  const int x00 = kPhysical + (k_columns ? 4 : 0);
  const int dcol = x00 + 4;
  const int cols = dcol + 1;
  out.J.resize(n, cols);
  Eigen::Matrix<double, 4, Eigen::Dynamic> S = Eigen::Matrix<double, 4, Eigen::Dynamic>::Zero(4, cols);
  for (int i = 0; i < 4; ++i) S(i, x00 + i) = 1.0;
  Eigen::Matrix<double, 4, Eigen::Dynamic> next(4, cols);
  for (Eigen::Index t = 0; t < n; ++t) {
    const double v = data.u(t) + offset;
    const double eps = data.y(t) - x(2);
    out.eps(t) = eps;
    out.J.row(t) = -S.row(2);
    next.noalias() = F * S;
    for (int j = 0; j < kPhysical; ++j) next.col(j) += d.dAd[j] * x + d.dBd[j] * v;
    if (k0 >= 0)
      for (int i = 0; i < 4; ++i) next(i, k0 + i) += eps;
    next.col(dcol) += d.Bd;
    S.swap(next);
    x = d.Ad * x + d.Bd * v + K * eps;
  }
  return out;
}

/// dK / d[ln theta (5), eta_u, eta_a] by central differences (4 x 7).
Eigen::Matrix<double, 4, 7> gainDerivatives(const FlexibleJointParams& p, double T,
                                            const NoiseRatios& noise) {
  auto perturbed = [&](int j, double factor) {
    FlexibleJointParams q = p;
    NoiseRatios r = noise;
    switch (j) {
      case 0: q.Ja *= factor; break;
      case 1: q.k *= factor; break;
      case 2: q.b *= factor; break;
      case 3: q.f *= factor; break;
      case 4: q.ktau *= factor; break;
      case 5: r.input = kNoiseRatioFloor + (r.input - kNoiseRatioFloor) * factor; break;
      default: r.arm = kNoiseRatioFloor + (r.arm - kNoiseRatioFloor) * factor; break;
    }
    return innovationsGain(q, T, r);
  };
  Eigen::Matrix<double, 4, 7> G;
  for (int j = 0; j < 7; ++j)
    G.col(j) = (perturbed(j, std::exp(kGainStep)) - perturbed(j, std::exp(-kGainStep))) /
               (2.0 * kGainStep);
  return G;
}

/// The cost of grey_box_pem.hpp for Eigen's Levenberg-Marquardt. Parameters for which the cost
/// cannot be computed (exp(z) overflows, no Kalman gain exists) get a huge but finite cost, so
/// that the minimiser rejects the step.
struct PemFunctor : Eigen::DenseFunctor<double> {
  PemFunctor(const IdentificationData& data, PemFocus focus, const FlexibleJointParams& fixed)
      : Eigen::DenseFunctor<double>(greyBoxParameterCount(focus), static_cast<int>(data.size())),
        data_(data),
        focus_(focus),
        fixed_(fixed) {}

  int operator()(const InputType& z, ValueType& fvec) const {
    try {
      const PredictionErrors e =
          greyBoxPredictionErrors(unpackGreyBox(z, focus_, fixed_, data_.T), focus_, data_, false);
      if (e.eps.allFinite() && e.eps.cwiseAbs().maxCoeff() < kHugeResidual) {
        fvec = e.eps;
        return 0;
      }
    } catch (const std::exception&) {
      // Treated as a huge cost below.
    }
    fvec.setConstant(kHugeResidual);
    return 0;
  }

  int df(const InputType& z, JacobianType& fjac) const {
    try {
      const PredictionErrors e =
          greyBoxPredictionErrors(unpackGreyBox(z, focus_, fixed_, data_.T), focus_, data_, true);
      if (!e.J.allFinite()) return -1;
      fjac = e.J;
      return 0;
    } catch (const std::exception&) {
      return -1;
    }
  }

  const IdentificationData& data_;
  PemFocus focus_;
  FlexibleJointParams fixed_;
};

struct StageResult {
  Eigen::VectorXd z;
  Eigen::LevenbergMarquardtSpace::Status status = Eigen::LevenbergMarquardtSpace::NotStarted;
  int iterations = 0;
  int function_evaluations = 0;
  int jacobian_evaluations = 0;
};

/// One Levenberg-Marquardt run of focus `focus` from z.
StageResult minimise(const IdentificationData& data, PemFocus focus,
                     const FlexibleJointParams& fixed, Eigen::VectorXd z,
                     const GreyBoxOptions& options) {
  PemFunctor functor(data, focus, fixed);
  Eigen::LevenbergMarquardt<PemFunctor> lm(functor);
  lm.setFtol(options.tolerance);
  lm.setXtol(options.tolerance);
  lm.setGtol(0.0);
  lm.setMaxfev(options.max_function_evaluations);
  StageResult r;
  r.status = lm.minimize(z);
  if (r.status == Eigen::LevenbergMarquardtSpace::ImproperInputParameters)
    throw std::runtime_error(std::string("estimateGreyBox: ") + statusText(r.status));
  r.z = z;
  r.iterations = static_cast<int>(lm.iterations());
  r.function_evaluations = static_cast<int>(lm.nfev());
  r.jacobian_evaluations = static_cast<int>(lm.njev());
  return r;
}

bool converged(Eigen::LevenbergMarquardtSpace::Status s) {
  using namespace Eigen::LevenbergMarquardtSpace;
  return s != TooManyFunctionEvaluation && s != UserAsked;
}

}  // namespace

const char* pemFocusName(PemFocus focus) noexcept {
  return focus == PemFocus::kPrediction ? "prediction" : "simulation";
}

PemFocus parsePemFocus(const std::string& name) {
  if (name == "prediction") return PemFocus::kPrediction;
  if (name == "simulation") return PemFocus::kSimulation;
  throw std::invalid_argument("focus must be prediction or simulation, got '" + name + "'");
}

Eigen::Vector4d innovationsGain(const FlexibleJointParams& params, double T,
                                const NoiseRatios& noise) {
  return kalman(params, T, noise).L.col(0);
}

int greyBoxParameterCount(PemFocus focus) noexcept { return Layout(focus).size; }

Eigen::VectorXd packGreyBox(const GreyBoxModel& model, PemFocus focus) {
  model.params.validate();
  const Layout l(focus);
  Eigen::VectorXd z(l.size);
  const FlexibleJointParams& p = model.params;
  z.head<kPhysical>() << std::log(p.Ja), std::log(p.k), std::log(p.b), std::log(p.f),
      std::log(p.ktau);
  if (l.eta >= 0) {
    for (const auto& [name, v] : {std::pair<const char*, double>{"input", model.noise.input},
                                  {"arm", model.noise.arm}}) {
      if (!std::isfinite(v) || v <= kNoiseRatioFloor) {
        std::ostringstream msg;
        msg << "packGreyBox: noise ratio " << name << " must be finite and > "
            << kNoiseRatioFloor << ", got " << v;
        throw std::invalid_argument(msg.str());
      }
    }
    z(l.eta) = etaOf(model.noise.input);
    z(l.eta + 1) = etaOf(model.noise.arm);
  }
  z.segment<4>(l.x0) = model.x0;
  z(l.d) = model.input_offset;
  return z;
}

GreyBoxModel unpackGreyBox(const Eigen::Ref<const Eigen::VectorXd>& z, PemFocus focus,
                           const FlexibleJointParams& fixed, double T) {
  const Layout l(focus);
  if (z.size() != l.size) {
    std::ostringstream msg;
    msg << "unpackGreyBox: z must have " << l.size << " entries for focus "
        << pemFocusName(focus) << ", got " << z.size();
    throw std::invalid_argument(msg.str());
  }
  GreyBoxModel m;
  m.params = fixed;
  m.params.Ja = std::exp(z(0));
  m.params.k = std::exp(z(1));
  m.params.b = std::exp(z(2));
  m.params.f = std::exp(z(3));
  m.params.ktau = std::exp(z(4));
  if (l.eta >= 0) {
    m.noise.input = ratioOf(z(l.eta));
    m.noise.arm = ratioOf(z(l.eta + 1));
    m.K = innovationsGain(m.params, T, m.noise);
  }
  m.x0 = z.segment<4>(l.x0);
  m.input_offset = z(l.d);
  return m;
}

PredictionErrors greyBoxPredictionErrors(const GreyBoxModel& model, PemFocus focus,
                                         const IdentificationData& data, bool with_jacobian) {
  checkData(data);
  model.params.validate();
  PredictionErrors out;
  if (focus == PemFocus::kSimulation) {
    Sensitivities s = runPredictor(model.params, Eigen::Vector4d::Zero(), model.x0,
                                   model.input_offset, data, with_jacobian, false);
    out.eps = std::move(s.eps);
    out.J = std::move(s.J);
    return out;
  }
  const Eigen::Vector4d K = innovationsGain(model.params, data.T, model.noise);
  Sensitivities s =
      runPredictor(model.params, K, model.x0, model.input_offset, data, with_jacobian, true);
  out.eps = std::move(s.eps);
  if (!with_jacobian) return out;
  // Internal columns: [ln theta 0..4, K 5..8, x0 9..12, d 13]; public: [ln theta, eta, x0, d].
  const Eigen::Matrix<double, 4, 7> G = gainDerivatives(model.params, data.T, model.noise);
  const Layout l(focus);
  out.J.resize(data.size(), l.size);
  const auto JK = s.J.middleCols<4>(kPhysical);
  out.J.leftCols<kPhysical>() = s.J.leftCols<kPhysical>() + JK * G.leftCols<kPhysical>();
  out.J.middleCols<2>(l.eta) = JK * G.rightCols<2>();
  out.J.middleCols<4>(l.x0) = s.J.middleCols<4>(kPhysical + 4);
  out.J.col(l.d) = s.J.col(kPhysical + 8);
  return out;
}

GreyBoxEstimate estimateGreyBox(const IdentificationData& estimation,
                                const FlexibleJointParams& initial, const GreyBoxOptions& options) {
  const Layout l(options.focus);
  estimation.validate(2 * l.size);
  initial.validate();
  if (options.max_function_evaluations < 1) {
    throw std::invalid_argument("estimateGreyBox: max_function_evaluations must be >= 1, got " +
                                std::to_string(options.max_function_evaluations));
  }
  if (!(options.tolerance > 0.0 && options.tolerance < 1.0)) {
    std::ostringstream msg;
    msg << "estimateGreyBox: tolerance must be in (0, 1), got " << options.tolerance;
    throw std::invalid_argument(msg.str());
  }

  // Stage 1, output error: from the initial model, x0 = [y(0)/r, 0, y(0), 0], d = 0.
  GreyBoxModel start;
  start.params = initial;
  start.noise = options.initial_noise;
  start.x0 << estimation.y(0) / initial.r, 0.0, estimation.y(0), 0.0;
  if (options.focus == PemFocus::kPrediction) (void)packGreyBox(start, PemFocus::kPrediction);
  const Eigen::VectorXd z_start = packGreyBox(start, PemFocus::kSimulation);
  Eigen::VectorXd f0(estimation.size());
  PemFunctor(estimation, PemFocus::kSimulation, initial)(z_start, f0);
  const double initial_cost = 0.5 * f0.squaredNorm();
  if (!std::isfinite(initial_cost) || f0(0) == kHugeResidual)
    throw std::runtime_error("estimateGreyBox: the output errors of the initial model are not "
                             "finite");
  StageResult stage = minimise(estimation, PemFocus::kSimulation, initial, z_start, options);
  int iterations = stage.iterations;
  int evaluations = stage.function_evaluations;
  int jacobians = stage.jacobian_evaluations;
  std::string status = statusText(stage.status);
  bool ok = converged(stage.status);

  // Stage 2, prediction: from the output-error model with the initial noise ratios.
  if (options.focus == PemFocus::kPrediction) {
    GreyBoxModel oe = unpackGreyBox(stage.z, PemFocus::kSimulation, initial, estimation.T);
    oe.noise = options.initial_noise;
    stage = minimise(estimation, PemFocus::kPrediction, initial,
                     packGreyBox(oe, PemFocus::kPrediction), options);
    iterations += stage.iterations;
    evaluations += stage.function_evaluations;
    jacobians += stage.jacobian_evaluations;
    status = statusText(stage.status);
    ok = ok && converged(stage.status);
  }

  GreyBoxEstimate est;
  est.focus = options.focus;
  est.model = unpackGreyBox(stage.z, options.focus, initial, estimation.T);
  est.status = status;
  est.converged = ok;
  est.iterations = iterations;
  est.function_evaluations = evaluations;
  est.jacobian_evaluations = jacobians;
  est.initial_cost = initial_cost;

  const PredictionErrors e = greyBoxPredictionErrors(est.model, options.focus, estimation, true);
  est.residuals = e.eps;
  est.cost = 0.5 * e.eps.squaredNorm();
  const double dof = static_cast<double>(estimation.size() - l.size);
  est.noise_variance = e.eps.squaredNorm() / dof;
  if (options.focus == PemFocus::kPrediction) {
    // Innovations variance sigma^2 = C P C' sigma_v^2 + sigma_v^2 (P for sigma_v = 1).
    const KalmanResult kr = kalman(est.model.params, estimation.T, est.model.noise);
    const double sv = std::sqrt(est.noise_variance / (1.0 + kr.P(2, 2)));
    est.measurement_noise_std = sv;
    est.input_noise_std = est.model.noise.input * sv;
    est.arm_noise_std = est.model.noise.arm * sv;
  }
  // cov(z) = sigma^2 (J'J)^+, with J's columns scaled to unit norm for the rank decision:
  // (Js' Js)^+ = V diag(1/lambda_i, lambda_i > 1e-12 lambda_max) V' (nz x nz, symmetric).
  Eigen::VectorXd scale = e.J.colwise().norm().transpose();
  for (Eigen::Index j = 0; j < scale.size(); ++j)
    if (!(scale(j) > 0.0) || !std::isfinite(scale(j))) scale(j) = 1.0;
  const Eigen::MatrixXd Js = e.J * scale.cwiseInverse().asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Js.transpose() * Js);
  if (eig.info() != Eigen::Success)
    throw std::runtime_error("estimateGreyBox: the eigenvalues of J'J did not converge");
  const Eigen::VectorXd lambda = eig.eigenvalues();
  const double cutoff = 1e-12 * lambda.cwiseAbs().maxCoeff();
  Eigen::VectorXd inv = Eigen::VectorXd::Zero(lambda.size());
  for (Eigen::Index i = 0; i < lambda.size(); ++i)
    if (lambda(i) > cutoff) inv(i) = 1.0 / lambda(i);
  const Eigen::MatrixXd pinv_normal =
      eig.eigenvectors() * inv.asDiagonal() * eig.eigenvectors().transpose();
  est.covariance = est.noise_variance * scale.cwiseInverse().asDiagonal() * pinv_normal *
                   scale.cwiseInverse().asDiagonal();
  const FlexibleJointParams& p = est.model.params;
  auto sd = [&](int j, double value) {
    return value * std::sqrt(std::max(0.0, est.covariance(j, j)));
  };
  est.std.Ja = sd(0, p.Ja);
  est.std.k = sd(1, p.k);
  est.std.b = sd(2, p.b);
  est.std.f = sd(3, p.f);
  est.std.ktau = sd(4, p.ktau);
  est.input_offset_std = std::sqrt(std::max(0.0, est.covariance(l.d, l.d)));
  return est;
}

}  // namespace flexarm
