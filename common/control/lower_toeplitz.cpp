#include "control/lower_toeplitz.hpp"

#include <fftw3.h>

#include <cassert>
#include <cmath>
#include <complex>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "control/fftw_planner.hpp"
#include "control/spd_inverse.hpp"

namespace flexarm {
namespace {

using Eigen::Index;

// The smallest 2^a 3^b 5^c 7^d >= n: lengths FFTW transforms fastest.
Index fftLength(Index n) {
  for (Index p = n;; ++p) {
    Index r = p;
    for (Index f : {2, 3, 5, 7})
      while (r % f == 0) r /= f;
    if (r == 1) return p;
  }
}

// fftw_malloc'd buffers of one transform, freed on scope exit.
struct FftBuffers {
  explicit FftBuffers(Index P)
      : real(static_cast<double*>(fftw_malloc(sizeof(double) * static_cast<std::size_t>(P)))),
        spectrum(static_cast<fftw_complex*>(
            fftw_malloc(sizeof(fftw_complex) * static_cast<std::size_t>(P / 2 + 1)))) {
    if (real == nullptr || spectrum == nullptr) {
      release();
      throw std::bad_alloc();
    }
  }
  ~FftBuffers() { release(); }
  FftBuffers(const FftBuffers&) = delete;
  FftBuffers& operator=(const FftBuffers&) = delete;
  void release() {
    if (real != nullptr) fftw_free(real);
    if (spectrum != nullptr) fftw_free(spectrum);
    real = nullptr;
    spectrum = nullptr;
  }
  double* real;
  fftw_complex* spectrum;
};

}  // namespace

struct LowerToeplitzProducts::Plans {
  fftw_plan forward = nullptr;   // real P -> bins 0 .. P / 2
  fftw_plan backward = nullptr;  // bins 0 .. P / 2 -> real P (unnormalised)
};

Eigen::VectorXd lowerToeplitzColumn(const Eigen::Ref<const Eigen::MatrixXd>& M) {
  const Index N = M.rows();
  if (N == 0 || M.cols() != N) return Eigen::VectorXd();
  const auto h = M.col(0);
  for (Index j = 1; j < N; ++j) {
    if ((M.col(j).head(j).array() != 0.0).any()) return Eigen::VectorXd();
    if ((M.col(j).tail(N - j).array() != h.head(N - j).array()).any()) return Eigen::VectorXd();
  }
  return h;
}

LowerToeplitzProducts::LowerToeplitzProducts(const Eigen::Ref<const Eigen::VectorXd>& h)
    : N_(h.size()), h_(h) {
  if (N_ == 0 || !h.allFinite()) {
    std::ostringstream msg;
    msg << "LowerToeplitzProducts: h must have N >= 1 finite entries, got " << N_
        << (N_ == 0 ? "" : " with a non-finite one");
    throw std::invalid_argument(msg.str());
  }
  P_ = fftLength(2 * N_ - 1);
  H_.resize(P_ / 2 + 1);  // everything that can throw comes before the plans
  FftBuffers buf(P_);
  auto plans = std::make_unique<Plans>();
  {
    const std::lock_guard<std::mutex> lock(fftwPlannerMutex());
    plans->forward =
        fftw_plan_dft_r2c_1d(static_cast<int>(P_), buf.real, buf.spectrum, FFTW_ESTIMATE);
    plans->backward =
        fftw_plan_dft_c2r_1d(static_cast<int>(P_), buf.spectrum, buf.real, FFTW_ESTIMATE);
    if (plans->forward == nullptr || plans->backward == nullptr) {
      if (plans->forward != nullptr) fftw_destroy_plan(plans->forward);
      if (plans->backward != nullptr) fftw_destroy_plan(plans->backward);
      std::ostringstream msg;
      msg << "LowerToeplitzProducts: FFTW could not plan real transforms of length " << P_;
      throw std::runtime_error(msg.str());
    }
  }
  plans_ = plans.release();
  Eigen::Map<Eigen::VectorXd> real(buf.real, P_);
  real.head(N_) = h;
  real.tail(P_ - N_).setZero();
  fftw_execute(plans_->forward);
  const double scale = 1.0 / static_cast<double>(P_);  // fftw's c2r is unnormalised
  for (Index k = 0; k <= P_ / 2; ++k)
    H_(k) = scale * std::complex<double>(buf.spectrum[k][0], buf.spectrum[k][1]);
}

LowerToeplitzProducts::~LowerToeplitzProducts() {
  const std::lock_guard<std::mutex> lock(fftwPlannerMutex());
  fftw_destroy_plan(plans_->forward);
  fftw_destroy_plan(plans_->backward);
  delete plans_;
}

// Per column x: x <- first N samples of IDFT(S . DFT([x; 0])), S = H (convolution with h) or
// conj(H) (correlation with h); P >= 2N - 1 keeps the circular products free of wrap-around.
void LowerToeplitzProducts::transformColumns(Eigen::Ref<Eigen::MatrixXd> X, bool conjugate) const {
  assert(X.rows() == N_);
  FftBuffers buf(P_);
  Eigen::Map<Eigen::VectorXd> real(buf.real, P_);
  auto* bins = reinterpret_cast<std::complex<double>*>(buf.spectrum);
  const Index K = P_ / 2 + 1;
  for (Index j = 0; j < X.cols(); ++j) {
    real.head(N_) = X.col(j);
    real.tail(P_ - N_).setZero();
    fftw_execute_dft_r2c(plans_->forward, buf.real, buf.spectrum);
    if (conjugate) {
      for (Index k = 0; k < K; ++k) bins[k] *= std::conj(H_(k));
    } else {
      for (Index k = 0; k < K; ++k) bins[k] *= H_(k);
    }
    fftw_execute_dft_c2r(plans_->backward, buf.spectrum, buf.real);
    X.col(j) = real.head(N_);
  }
}

void LowerToeplitzProducts::applyInPlace(Eigen::Ref<Eigen::MatrixXd> X) const {
  transformColumns(X, /*conjugate=*/false);
}

void LowerToeplitzProducts::applyTransposeInPlace(Eigen::Ref<Eigen::MatrixXd> X) const {
  transformColumns(X, /*conjugate=*/true);
}

// Column j of T^T diag(w) T is T^T (w . T e_j), T e_j = [0_j; h(0 .. N-1-j)]; only its rows
// j .. N-1 are kept.
Eigen::MatrixXd LowerToeplitzProducts::gram(const Eigen::Ref<const Eigen::VectorXd>& w) const {
  if (w.size() != N_) {
    std::ostringstream msg;
    msg << "LowerToeplitzProducts::gram: w has " << w.size() << " entries, T is " << N_ << "x"
        << N_;
    throw std::invalid_argument(msg.str());
  }
  Eigen::MatrixXd G(N_, N_);
  FftBuffers buf(P_);
  Eigen::Map<Eigen::VectorXd> real(buf.real, P_);
  auto* bins = reinterpret_cast<std::complex<double>*>(buf.spectrum);
  const Index K = P_ / 2 + 1;
  for (Index j = 0; j < N_; ++j) {
    real.head(j).setZero();
    real.segment(j, N_ - j) = w.tail(N_ - j).cwiseProduct(h_.head(N_ - j));
    real.tail(P_ - N_).setZero();
    fftw_execute_dft_r2c(plans_->forward, buf.real, buf.spectrum);
    for (Index k = 0; k < K; ++k) bins[k] *= std::conj(H_(k));
    fftw_execute_dft_c2r(plans_->backward, buf.spectrum, buf.real);
    G.col(j).tail(N_ - j) = real.segment(j, N_ - j);
  }
  mirrorLowerTriangle(G);
  return G;
}

}  // namespace flexarm
