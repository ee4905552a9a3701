#include "ilc/matrix_free_analysis.hpp"

#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>

namespace flexarm {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

void checkOptions(Index n, const KrylovOptions& o, const char* who) {
  if (n < 1 || o.dimension < 1 || o.max_restarts < 0 || !std::isfinite(o.tolerance) ||
      o.tolerance < 0.0) {
    std::ostringstream msg;
    msg << who << ": need n >= 1, dimension >= 1, max_restarts >= 0, tolerance >= 0; got n "
        << n << ", dimension " << o.dimension << ", max_restarts " << o.max_restarts
        << ", tolerance " << o.tolerance;
    throw std::invalid_argument(msg.str());
  }
}

VectorXd applyChecked(const LinearOperator& op, const VectorXd& x, const char* who) {
  VectorXd y = op(x);
  if (y.size() != x.size() || !y.allFinite()) {
    std::ostringstream msg;
    msg << who << ": the operator returned " << y.size() << " entries for " << x.size()
        << (y.size() == x.size() ? " (non-finite values)" : "");
    throw std::runtime_error(msg.str());
  }
  return y;
}

// max |Ritz value| of `op` by restarted Arnoldi (Lanczos when op is symmetric).
double dominantRitz(const LinearOperator& op, Index n, const KrylovOptions& o, const char* who) {
  checkOptions(n, o, who);
  const Index k = std::min<Index>(o.dimension, n);
  std::mt19937 gen(o.seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  VectorXd v(n);
  for (Index i = 0; i < n; ++i) v(i) = uniform(gen);
  v.normalize();
  double estimate = 0.0, previous = -1.0;
  MatrixXd V(n, k + 1);
  for (int cycle = 0; cycle <= o.max_restarts; ++cycle) {
    MatrixXd H = MatrixXd::Zero(k + 1, k);
    V.col(0) = v;
    Index size = k;
    bool invariant = false;
    for (Index j = 0; j < k; ++j) {
      VectorXd w = applyChecked(op, V.col(j), who);
      const double scale = w.norm();
      for (int pass = 0; pass < 2; ++pass) {  // modified Gram-Schmidt, twice
        for (Index i = 0; i <= j; ++i) {
          const double h = V.col(i).dot(w);
          H(i, j) += h;
          w -= h * V.col(i);
        }
      }
      const double beta = w.norm();
      if (beta <= 1e-12 * scale || j + 1 == n) {  // an invariant subspace: the Ritz values are exact
        size = j + 1;
        invariant = true;
        break;
      }
      H(j + 1, j) = beta;
      V.col(j + 1) = w / beta;
    }
    Eigen::EigenSolver<MatrixXd> es(H.topLeftCorner(size, size), /*computeEigenvectors=*/true);
    if (es.info() != Eigen::Success) {
      throw std::runtime_error(std::string(who) + ": the Hessenberg eigenvalues did not converge");
    }
    Index best = 0;
    es.eigenvalues().cwiseAbs().maxCoeff(&best);
    estimate = std::abs(es.eigenvalues()(best));
    if (invariant) return estimate;
    if (cycle > 0 && std::abs(estimate - previous) <= o.tolerance * estimate) return estimate;
    previous = estimate;
    // Restart on the dominant Ritz vector (real and imaginary parts for a complex pair).
    const Eigen::VectorXcd x = V.leftCols(size) * es.eigenvectors().col(best);
    v = x.real() + x.imag();
    const double norm = v.norm();
    if (!(norm > 0.0)) return estimate;
    v /= norm;
  }
  return estimate;
}

}  // namespace

double spectralRadiusEstimate(const LinearOperator& op, Index n, const KrylovOptions& options) {
  return dominantRitz(op, n, options, "spectralRadiusEstimate");
}

double norm2Estimate(const LinearOperator& op, const LinearOperator& op_t, Index n,
                     const KrylovOptions& options) {
  const LinearOperator gram = [&op, &op_t](const VectorXd& x) {
    const VectorXd y = op(x);
    if (y.size() != x.size()) return VectorXd();
    return op_t(y);
  };
  return std::sqrt(dominantRitz(gram, n, options, "norm2Estimate"));
}

IlcPrediction predictIlcMatrixFree(const IlcUpdater& ilc, const TrialChannel& learn,
                                   const TrialChannel& eval,
                                   const Eigen::Ref<const VectorXd>& ref_in,
                                   const Eigen::Ref<const VectorXd>& ref_out, int iterations,
                                   const MatrixFreeOptions& options) {
  const Index N = ilc.samples();
  auto siso = [N](const TrialChannel& c) {
    return c.samples() == N && c.inputs() == 1 && c.outputs() == 1;
  };
  if (ilc.inputs() != 1 || ilc.outputs() != 1 || !siso(learn) || !siso(eval) ||
      ref_in.size() != N || ref_out.size() != N || iterations < 0) {
    std::ostringstream msg;
    msg << "predictIlcMatrixFree: need a single-input single-output ILC and channels of N = " << N
        << " samples, references of length N (got " << ref_in.size() << ", " << ref_out.size()
        << "), iterations >= 0 (got " << iterations << ")";
    throw std::invalid_argument(msg.str());
  }
  const VectorXd tr_learn = learn.applyTr(ref_in), tr_eval = eval.applyTr(ref_in);
  if (tr_learn.size() != N || tr_eval.size() != N)
    throw std::invalid_argument("predictIlcMatrixFree: both channels need one reference input");
  const VectorXd free_learn = ref_out - tr_learn;
  const VectorXd free_eval = ref_out - tr_eval;

  IlcPrediction out;
  out.matrix_free = true;
  VectorXd U = VectorXd::Zero(N);
  out.max_error.resize(iterations + 1);
  out.rms_error.resize(iterations + 1);
  for (int k = 0; k <= iterations; ++k) {
    const VectorXd e_eval = free_eval - eval.applyTu(U);
    out.max_error(k) = e_eval.cwiseAbs().maxCoeff();
    out.rms_error(k) = std::sqrt(e_eval.squaredNorm() / static_cast<double>(N));
    if (k < iterations) U = ilc.update(U, free_learn - learn.applyTu(U));
  }
  out.final_input = U;

  const LinearOperator G = [&ilc, &learn](const VectorXd& x) {
    return ilc.update(x, -learn.applyTu(x));
  };
  const LinearOperator Gt = [&ilc, &learn](const VectorXd& y) {
    VectorXd qt, rt;
    ilc.updateAdjoint(y, qt, rt);
    if (qt.size() != y.size()) return VectorXd();
    return VectorXd(qt - learn.applyTuTranspose(rt));
  };
  if (options.spectral_radius) out.spectral_radius = spectralRadiusEstimate(G, N, options.krylov);
  if (options.norm2) out.norm2 = norm2Estimate(G, Gt, N, options.krylov);
  return out;
}

}  // namespace flexarm
