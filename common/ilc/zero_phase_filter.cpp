#include "ilc/zero_phase_filter.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace flexarm {

std::vector<FilterSection> butterworthLowPass(int order, double cutoff_hz, double sample_time) {
  if (order < 1 || order > 8) {
    throw std::invalid_argument("butterworthLowPass: order must be 1 .. 8, got " +
                                std::to_string(order));
  }
  if (!std::isfinite(sample_time) || sample_time <= 0.0) {
    std::ostringstream msg;
    msg << "butterworthLowPass: sample time must be finite and > 0, got " << sample_time;
    throw std::invalid_argument(msg.str());
  }
  const double nyquist = 0.5 / sample_time;
  if (!std::isfinite(cutoff_hz) || cutoff_hz <= 0.0 || cutoff_hz >= nyquist) {
    std::ostringstream msg;
    msg << "butterworthLowPass: cut-off must be in (0, " << nyquist << ") Hz, got " << cutoff_hz;
    throw std::invalid_argument(msg.str());
  }
  // The analog prototype (cut-off 1 rad/s) through s = c (1 - z^-1) / (1 + z^-1), with
  // c = 1 / tan(pi fc T): the digital cut-off is then fc exactly.
  const double c = 1.0 / std::tan(M_PI * cutoff_hz * sample_time);
  std::vector<FilterSection> sections;
  for (int k = 1; k <= order / 2; ++k) {
    // The pair of prototype poles exp(i pi (2k + n - 1) / (2n)): s^2 + a s + 1.
    const double a = 2.0 * std::sin(M_PI * (2.0 * k - 1.0) / (2.0 * order));
    const double d0 = c * c + a * c + 1.0;
    FilterSection s;
    s.b0 = 1.0 / d0;
    s.b1 = 2.0 / d0;
    s.b2 = 1.0 / d0;
    s.a1 = 2.0 * (1.0 - c * c) / d0;
    s.a2 = (c * c - a * c + 1.0) / d0;
    sections.push_back(s);
  }
  if (order % 2 == 1) {  // the real pole -1: s + 1
    FilterSection s;
    s.b0 = 1.0 / (c + 1.0);
    s.b1 = 1.0 / (c + 1.0);
    s.a1 = (1.0 - c) / (c + 1.0);
    sections.push_back(s);
  }
  return sections;
}

std::complex<double> frequencyResponse(const std::vector<FilterSection>& sections, double w) {
  const std::complex<double> z1 = std::polar(1.0, -w);  // z^-1
  const std::complex<double> z2 = z1 * z1;
  std::complex<double> h = 1.0;
  for (const FilterSection& s : sections)
    h *= (s.b0 + s.b1 * z1 + s.b2 * z2) / (1.0 + s.a1 * z1 + s.a2 * z2);
  return h;
}

namespace {

// One section over y in place, from rest, in time order (kStep = 1: B) or reversed
// (kStep = -1: J B J).
template <int kStep>
void runSection(const FilterSection& s, Eigen::Ref<Eigen::VectorXd> y) {
  const Eigen::Index N = y.size();
  double x1 = 0.0, x2 = 0.0, y1 = 0.0, y2 = 0.0;
  for (Eigen::Index i = 0; i < N; ++i) {
    const Eigen::Index t = kStep > 0 ? i : N - 1 - i;
    const double in = y(t);
    const double out = s.b0 * in + s.b1 * x1 + s.b2 * x2 - s.a1 * y1 - s.a2 * y2;
    x2 = x1;
    x1 = in;
    y2 = y1;
    y1 = out;
    y(t) = out;
  }
}

}  // namespace

Eigen::VectorXd filterForward(const std::vector<FilterSection>& sections,
                              const Eigen::Ref<const Eigen::VectorXd>& x) {
  Eigen::VectorXd y = x;
  for (const FilterSection& s : sections) runSection<1>(s, y);
  return y;
}

void filterZeroPhaseInPlace(const std::vector<FilterSection>& sections,
                            Eigen::Ref<Eigen::VectorXd> y) {
  for (const FilterSection& s : sections) runSection<1>(s, y);
  for (const FilterSection& s : sections) runSection<-1>(s, y);
}

Eigen::VectorXd filterZeroPhase(const std::vector<FilterSection>& sections,
                                const Eigen::Ref<const Eigen::VectorXd>& x) {
  Eigen::VectorXd y = x;
  filterZeroPhaseInPlace(sections, y);
  return y;
}

}  // namespace flexarm
