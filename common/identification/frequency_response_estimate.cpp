#include "identification/frequency_response_estimate.hpp"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "control/fftw_planner.hpp"

namespace flexarm {

namespace {

constexpr double kPi = 3.14159265358979323846;

// One r2c plan of length L with its buffers, freed on scope exit.
class RealFft {
 public:
  explicit RealFft(int L)
      : L_(L),
        in_(static_cast<double*>(fftw_malloc(sizeof(double) * L))),
        out_(static_cast<fftw_complex*>(fftw_malloc(sizeof(fftw_complex) * (L / 2 + 1)))) {
    if (in_ && out_) {
      const std::lock_guard<std::mutex> lock(fftwPlannerMutex());
      plan_ = fftw_plan_dft_r2c_1d(L_, in_, out_, FFTW_ESTIMATE);
    }
    if (!plan_) {
      release();
      throw std::runtime_error("estimateFrequencyResponse: FFTW could not plan a transform of " +
                               std::to_string(L) + " samples");
    }
  }
  ~RealFft() { release(); }
  RealFft(const RealFft&) = delete;
  RealFft& operator=(const RealFft&) = delete;

  /// The DFT of x (L samples) at bins 0 .. L / 2.
  Eigen::VectorXcd operator()(const Eigen::VectorXd& x) {
    for (int i = 0; i < L_; ++i) in_[i] = x(i);
    fftw_execute(plan_);
    Eigen::VectorXcd X(L_ / 2 + 1);
    for (int k = 0; k <= L_ / 2; ++k) X(k) = std::complex<double>(out_[k][0], out_[k][1]);
    return X;
  }

 private:
  void release() {
    if (plan_) {
      const std::lock_guard<std::mutex> lock(fftwPlannerMutex());
      fftw_destroy_plan(plan_);
    }
    if (in_) fftw_free(in_);
    if (out_) fftw_free(out_);
    plan_ = nullptr;
    in_ = nullptr;
    out_ = nullptr;
  }
  int L_;
  double* in_ = nullptr;
  fftw_complex* out_ = nullptr;
  fftw_plan plan_ = nullptr;
};

// x minus its least-squares line, times the Hann window.
Eigen::VectorXd detrendedWindowed(const Eigen::Ref<const Eigen::VectorXd>& x,
                                  const Eigen::VectorXd& window) {
  const Eigen::Index L = x.size();
  const Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(L, 0.0, static_cast<double>(L - 1));
  const double tm = t.mean(), xm = x.mean();
  const double slope =
      ((t.array() - tm) * (x.array() - xm)).sum() / (t.array() - tm).square().sum();
  return ((x.array() - xm - slope * (t.array() - tm)) * window.array()).matrix();
}

}  // namespace

FrequencyResponseEstimate estimateFrequencyResponse(const Eigen::Ref<const Eigen::VectorXd>& u,
                                                    const Eigen::Ref<const Eigen::VectorXd>& y,
                                                    const SpectralOptions& o) {
  std::ostringstream msg;
  if (u.size() != y.size()) {
    msg << "estimateFrequencyResponse: u has " << u.size() << " samples, y " << y.size();
  } else if (o.segment < 16 || o.segment > u.size()) {
    msg << "estimateFrequencyResponse: segment must be 16 .. " << u.size()
        << " samples (the record's length), got " << o.segment;
  } else if (!std::isfinite(o.overlap) || o.overlap < 0.0 || o.overlap > 0.9) {
    msg << "estimateFrequencyResponse: overlap must be in [0, 0.9], got " << o.overlap;
  }
  for (Eigen::Index i = 0; msg.str().empty() && i < u.size(); ++i) {
    if (!std::isfinite(u(i)) || !std::isfinite(y(i)))
      msg << "estimateFrequencyResponse: sample " << i << " is not finite (u " << u(i) << ", y "
          << y(i) << ")";
  }
  if (!msg.str().empty()) throw std::invalid_argument(msg.str());

  if (o.integrating && u.size() > o.segment) {
    const Eigen::Index n = u.size() - 1;
    SpectralOptions plain = o;
    plain.integrating = false;
    FrequencyResponseEstimate e =
        estimateFrequencyResponse(u.tail(n), y.tail(n) - y.head(n), plain);
    for (Eigen::Index i = 0; i < e.w.size(); ++i) e.response(i) /= 1.0 - std::polar(1.0, -e.w(i));
    return e;
  }
  const int L = o.segment;
  const int hop = std::max(1, static_cast<int>(std::lround(L * (1.0 - o.overlap))));
  Eigen::VectorXd window(L);
  for (int i = 0; i < L; ++i) window(i) = 0.5 - 0.5 * std::cos(2.0 * kPi * i / L);  // periodic Hann
  RealFft fft(L);
  const int bins = L / 2;  // k = 1 .. L / 2
  Eigen::VectorXd suu = Eigen::VectorXd::Zero(bins), syy = Eigen::VectorXd::Zero(bins);
  Eigen::VectorXcd syu = Eigen::VectorXcd::Zero(bins);
  FrequencyResponseEstimate e;
  for (Eigen::Index start = 0; start + L <= u.size(); start += hop) {
    const Eigen::VectorXcd U = fft(detrendedWindowed(u.segment(start, L), window));
    const Eigen::VectorXcd Y = fft(detrendedWindowed(y.segment(start, L), window));
    for (int k = 1; k <= bins; ++k) {
      suu(k - 1) += std::norm(U(k));
      syy(k - 1) += std::norm(Y(k));
      syu(k - 1) += Y(k) * std::conj(U(k));
    }
    ++e.segments;
  }
  if (!(suu.maxCoeff() > 0.0))
    throw std::runtime_error("estimateFrequencyResponse: the input u has no power (constant)");
  e.w.resize(bins);
  e.response.resize(bins);
  e.coherence.resize(bins);
  for (int k = 1; k <= bins; ++k) {
    const Eigen::Index i = k - 1;
    e.w(i) = 2.0 * kPi * k / L;
    e.response(i) = suu(i) > 0.0 ? syu(i) / suu(i) : std::complex<double>(0.0, 0.0);
    const double den = suu(i) * syy(i);
    e.coherence(i) = den > 0.0 ? std::min(1.0, std::norm(syu(i)) / den) : 0.0;
  }
  return e;
}

}  // namespace flexarm
