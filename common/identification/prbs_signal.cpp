#include "identification/prbs_signal.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace flexarm {
namespace {

[[noreturn]] void fail(const char* field, const char* rule, double value) {
  std::ostringstream msg;
  msg.precision(17);
  msg << "PrbsSignal: " << field << " must be " << rule << ", got " << value;
  throw std::invalid_argument(msg.str());
}

}  // namespace

PrbsSignal::PrbsSignal(const PrbsSpec& spec) : spec_(spec) {
  if (!std::isfinite(spec_.amplitude) || spec_.amplitude <= 0.0)
    fail("amplitude", "finite and > 0", spec_.amplitude);
  if (!(spec_.change_probability > 0.0 && spec_.change_probability <= 1.0))
    fail("change_probability", "in (0, 1]", spec_.change_probability);
  reset();
}

void PrbsSignal::reset() noexcept {
  // A fixed tag word keeps this stream apart from the simulator's noise with the same seed.
  std::seed_seq seq{static_cast<std::uint32_t>(spec_.seed),
                    static_cast<std::uint32_t>(spec_.seed >> 32), std::uint32_t{0x50524253u}};
  rng_.seed(seq);
  level_ = spec_.amplitude;
  started_ = false;
}

double PrbsSignal::uniform() noexcept {
  constexpr double kScale = 1.0 / 9007199254740992.0;  // 2^-53
  return static_cast<double>(rng_() >> 11) * kScale;
}

double PrbsSignal::next() noexcept {
  if (!started_) {
    started_ = true;
    return level_;
  }
  if (uniform() < spec_.change_probability) level_ = -level_;
  return level_;
}

Eigen::VectorXd PrbsSignal::sequence(const PrbsSpec& spec, Eigen::Index n) {
  if (n < 0) {
    std::ostringstream msg;
    msg << "PrbsSignal::sequence: n must be >= 0, got " << n;
    throw std::invalid_argument(msg.str());
  }
  PrbsSignal s(spec);
  Eigen::VectorXd u(n);
  for (Eigen::Index t = 0; t < n; ++t) u(t) = s.next();
  return u;
}

}  // namespace flexarm
