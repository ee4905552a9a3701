#include "ilc/lifted_ilc.hpp"

#include <cmath>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "control/lower_toeplitz.hpp"
#include "control/spd_inverse.hpp"

namespace flexarm {
namespace {

constexpr Eigen::Index kToeplitzMinSamples = 128;

Eigen::VectorXd weightVector(const Eigen::VectorXd& w, Eigen::Index N, double fill,
                             const char* name) {
  if (w.size() == 0) return Eigen::VectorXd::Constant(N, fill);
  if (w.size() != N) {
    std::ostringstream msg;
    msg << "LiftedIlc: " << name << " has " << w.size() << " entries, the trial " << N;
    throw std::invalid_argument(msg.str());
  }
  for (Eigen::Index i = 0; i < N; ++i) {
    if (!std::isfinite(w(i)) || w(i) < 0.0) {
      std::ostringstream msg;
      msg << "LiftedIlc: " << name << "[" << i << "] must be finite and >= 0, got " << w(i);
      throw std::invalid_argument(msg.str());
    }
  }
  return w;
}

}  // namespace

LiftedIlc::LiftedIlc(const Eigen::Ref<const Eigen::MatrixXd>& Tu, const IlcWeights& weights) {
  const Eigen::Index N = Tu.rows();
  if (N == 0 || Tu.cols() != N) {
    std::ostringstream msg;
    msg << "LiftedIlc: Tu must be N x N with N >= 1, got " << Tu.rows() << "x" << Tu.cols();
    throw std::invalid_argument(msg.str());
  }
  if (!Tu.allFinite()) throw std::invalid_argument("LiftedIlc: Tu has non-finite entries");
  if (!std::isfinite(weights.lambda) || weights.lambda < 0.0) {
    std::ostringstream msg;
    msg << "LiftedIlc: lambda must be finite and >= 0, got " << weights.lambda;
    throw std::invalid_argument(msg.str());
  }
  if (weights.wu.size() == 0 && (!std::isfinite(weights.rho) || weights.rho < 0.0)) {
    std::ostringstream msg;
    msg << "LiftedIlc: rho must be finite and >= 0, got " << weights.rho;
    throw std::invalid_argument(msg.str());
  }
  const Eigen::VectorXd we = weightVector(weights.we, N, 1.0, "we");
  const Eigen::VectorXd wu = weightVector(weights.wu, N, weights.rho, "wu");
  if (weights.lambda == 0.0 && wu.minCoeff() <= 0.0) {
    Eigen::Index i = 0;
    wu.minCoeff(&i);
    std::ostringstream msg;
    msg << "LiftedIlc: lambda = 0 needs every wu > 0 (Tu^T We Tu alone is singular), got wu["
        << i << "] = " << wu(i);
    throw std::invalid_argument(msg.str());
  }

  // Every lifted closed loop's Tu is lower-triangular Toeplitz: its products then come from
  // FFTs. Below kToeplitzMinSamples the dense products cost as little and round less.
  std::optional<LowerToeplitzProducts> toeplitz;
  if (N >= kToeplitzMinSamples) {
    const Eigen::VectorXd h = lowerToeplitzColumn(Tu);
    if (h.size() == N) toeplitz.emplace(h);
  }

  // A1 = lambda I + Tu^T We Tu
  Eigen::MatrixXd A1;
  if (toeplitz) {
    A1 = toeplitz->gram(we);
  } else {
    const Eigen::MatrixXd S = we.cwiseSqrt().asDiagonal() * Tu;  // Tu^T We Tu = S^T S
    A1 = Eigen::MatrixXd::Zero(N, N);
    A1.selfadjointView<Eigen::Lower>().rankUpdate(S.adjoint());
    mirrorLowerTriangle(A1);
  }
  A1.diagonal().array() += weights.lambda;

  // X2 = A2^{-1}, A2 = Wu + A1
  Eigen::MatrixXd X2 = A1;
  X2.diagonal() += wu;
  if (invertSpdInPlace(X2) != Eigen::Success)
    throw std::runtime_error("LiftedIlc: Wu + lambda I + Tu^T We Tu is not positive definite");

  // X Tu^T We for a symmetric X (consumed): by FFT as its transpose We Tu X.
  auto timesTuTWe = [&](Eigen::MatrixXd&& X) {
    if (!toeplitz) return Eigen::MatrixXd(X * Tu.transpose() * we.asDiagonal());
    toeplitz->applyInPlace(X);
    X.array().colwise() *= we.array();
    X.transposeInPlace();
    return std::move(X);
  };
  if (weights.lambda > 0.0) {
    if (invertSpdInPlace(A1) != Eigen::Success)  // A1 <- A1^{-1}
      throw std::runtime_error("LiftedIlc: lambda I + Tu^T We Tu is not positive definite");
    L_ = timesTuTWe(std::move(A1));  // L = A1^{-1} Tu^T We
  } else {
    R_ = timesTuTWe(Eigen::MatrixXd(X2));  // R = A2^{-1} Tu^T We
  }
  // Q = A2^{-1} A1 = A2^{-1} (A2 - Wu) = I - X2 Wu
  Q_ = std::move(X2);
  Q_.array().rowwise() *= -wu.transpose().array();
  Q_.diagonal().array() += 1.0;
}

Eigen::VectorXd LiftedIlc::update(const Eigen::Ref<const Eigen::VectorXd>& U,
                                  const Eigen::Ref<const Eigen::VectorXd>& E) const {
  if (U.size() != Q_.rows() || E.size() != Q_.rows()) return Eigen::VectorXd();
  if (hasL()) return Q_ * (U + L_ * E);
  return Q_ * U + R_ * E;
}

void LiftedIlc::updateAdjoint(const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::VectorXd& qt_y,
                              Eigen::VectorXd& rt_y) const {
  if (y.size() != Q_.rows()) {
    qt_y.resize(0);
    rt_y.resize(0);
    return;
  }
  qt_y = Q_.transpose() * y;
  rt_y = hasL() ? Eigen::VectorXd(L_.transpose() * qt_y) : Eigen::VectorXd(R_.transpose() * y);
}

Eigen::MatrixXd LiftedIlc::iterationMatrix(const Eigen::Ref<const Eigen::MatrixXd>& Tu) const {
  const Eigen::Index N = Q_.rows();
  if (Tu.rows() != N || Tu.cols() != N) {
    std::ostringstream msg;
    msg << "LiftedIlc::iterationMatrix: Tu must be " << N << "x" << N << ", got " << Tu.rows()
        << "x" << Tu.cols();
    throw std::invalid_argument(msg.str());
  }
  if (hasL()) return Q_ * (Eigen::MatrixXd::Identity(N, N) - L_ * Tu);
  return Q_ - R_ * Tu;
}

std::size_t LiftedIlc::memoryBytes() const noexcept {
  return sizeof(double) * static_cast<std::size_t>(Q_.size() + L_.size() + R_.size());
}

IlcPrediction predictIlc(const LiftedIlc& ilc, const IlcPlantChannels& p,
                         const Eigen::Ref<const Eigen::VectorXd>& ref_in,
                         const Eigen::Ref<const Eigen::VectorXd>& ref_out, int iterations) {
  const Eigen::Index N = ilc.samples();
  auto square = [N](const Eigen::MatrixXd& M) { return M.rows() == N && M.cols() == N; };
  if (!square(p.Tu_learn) || !square(p.Tr_learn) || !square(p.Tu_eval) || !square(p.Tr_eval) ||
      ref_in.size() != N || ref_out.size() != N || iterations < 0) {
    std::ostringstream msg;
    msg << "predictIlc: every matrix must be " << N << "x" << N << " and both references of "
        << "length " << N << " (got " << ref_in.size() << ", " << ref_out.size()
        << "), iterations >= 0 (got " << iterations << ")";
    throw std::invalid_argument(msg.str());
  }
  IlcPrediction out;
  const Eigen::MatrixXd G = ilc.iterationMatrix(p.Tu_learn);
  Eigen::EigenSolver<Eigen::MatrixXd> es(G, /*computeEigenvectors=*/false);
  if (es.info() != Eigen::Success)
    throw std::runtime_error("predictIlc: eigenvalues of Q (I - L Tu) did not converge");
  out.spectral_radius = es.eigenvalues().cwiseAbs().maxCoeff();
  Eigen::BDCSVD<Eigen::MatrixXd> svd(G);
  if (svd.info() != Eigen::Success)
    throw std::runtime_error("predictIlc: singular values of Q (I - L Tu) did not converge");
  out.norm2 = svd.singularValues()(0);

  const Eigen::VectorXd free_learn = ref_out - p.Tr_learn * ref_in;
  const Eigen::VectorXd free_eval = ref_out - p.Tr_eval * ref_in;
  Eigen::VectorXd U = Eigen::VectorXd::Zero(N);
  out.max_error.resize(iterations + 1);
  out.rms_error.resize(iterations + 1);
  for (int k = 0; k <= iterations; ++k) {
    const Eigen::VectorXd e_eval = free_eval - p.Tu_eval * U;
    out.max_error(k) = e_eval.cwiseAbs().maxCoeff();
    out.rms_error(k) = std::sqrt(e_eval.squaredNorm() / static_cast<double>(N));
    if (k < iterations) U = ilc.update(U, free_learn - p.Tu_learn * U);
  }
  out.final_input = U;
  return out;
}

}  // namespace flexarm
