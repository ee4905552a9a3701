#include "ilc/frequency_condition.hpp"

#include <cmath>
#include <complex>
#include <sstream>
#include <stdexcept>

#include "control/closed_loop.hpp"
#include "ilc/zero_phase_filter.hpp"

namespace flexarm {

using cd = std::complex<double>;
using Eigen::Index;
using Eigen::VectorXcd;

Eigen::VectorXcd liftedFrequencyResponse(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                         const Eigen::Ref<const Eigen::VectorXd>& B,
                                         const Eigen::Ref<const Eigen::RowVectorXd>& C,
                                         const Eigen::Ref<const Eigen::VectorXd>& w) {
  VectorXcd G = transferFunctionResponse(A, B, C, w);  // C (zI - A)^{-1} B
  for (Index i = 0; i < w.size(); ++i) G(i) *= std::polar(1.0, w(i));
  return G;
}

namespace {

void checkNonNegative(const char* who, const char* name, double v) {
  if (std::isfinite(v) && v >= 0.0) return;
  std::ostringstream msg;
  msg << who << ": " << name << " must be finite and >= 0, got " << v;
  throw std::invalid_argument(msg.str());
}

void checkPositive(const char* who, const char* name, double v) {
  if (std::isfinite(v) && v > 0.0) return;
  std::ostringstream msg;
  msg << who << ": " << name << " must be finite and > 0, got " << v;
  throw std::invalid_argument(msg.str());
}

}  // namespace

LawFrequencyResponse normOptimalFrequencyResponse(const Eigen::Ref<const VectorXcd>& G_model,
                                                  double lambda, double rho) {
  checkPositive("normOptimalFrequencyResponse", "lambda", lambda);
  checkNonNegative("normOptimalFrequencyResponse", "rho", rho);
  LawFrequencyResponse r{VectorXcd(G_model.size()), VectorXcd(G_model.size())};
  for (Index i = 0; i < G_model.size(); ++i) {
    const double g2 = std::norm(G_model(i));
    const double den = rho + lambda + g2;
    r.Q(i) = (lambda + g2) / den;
    r.R(i) = std::conj(G_model(i)) / den;
  }
  return r;
}

LawFrequencyResponse gradientFrequencyResponse(const Eigen::Ref<const VectorXcd>& G_model,
                                               double beta, double rho) {
  checkPositive("gradientFrequencyResponse", "beta", beta);
  checkNonNegative("gradientFrequencyResponse", "rho", rho);
  LawFrequencyResponse r{VectorXcd::Constant(G_model.size(), cd(1.0 - beta * rho, 0.0)),
                         beta * G_model.conjugate()};
  return r;
}

LawFrequencyResponse heuristicFrequencyResponse(const HeuristicIlcSettings& s, double sample_time,
                                                const Eigen::Ref<const Eigen::VectorXd>& w) {
  checkPositive("heuristicFrequencyResponse", "gain", s.gain);
  if (s.lead < 0) {
    std::ostringstream msg;
    msg << "heuristicFrequencyResponse: lead must be >= 0, got " << s.lead;
    throw std::invalid_argument(msg.str());
  }
  const std::vector<FilterSection> f = butterworthLowPass(s.filter_order, s.cutoff_hz, sample_time);
  LawFrequencyResponse r{VectorXcd(w.size()), VectorXcd(w.size())};
  for (Index i = 0; i < w.size(); ++i) {
    const double q = std::norm(frequencyResponse(f, w(i)));  // forward and backward: |H|^2
    r.Q(i) = q;
    r.R(i) = s.gain * q * std::polar(1.0, w(i) * s.lead);  // the lead: e^{iw delta}
  }
  return r;
}

ConvergenceCondition convergenceCondition(const LawFrequencyResponse& law,
                                          const Eigen::Ref<const VectorXcd>& G_plant) {
  if (law.Q.size() == 0 || law.Q.size() != law.R.size() || law.Q.size() != G_plant.size()) {
    std::ostringstream msg;
    msg << "convergenceCondition: Q, R and G need one common length > 0; got " << law.Q.size()
        << ", " << law.R.size() << ", " << G_plant.size();
    throw std::invalid_argument(msg.str());
  }
  ConvergenceCondition c;
  c.factor = (law.Q - law.R.cwiseProduct(G_plant)).cwiseAbs();
  c.max_factor = c.factor.maxCoeff(&c.at);
  return c;
}

}  // namespace flexarm
