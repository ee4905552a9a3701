#include "reference/s_curve.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace flexarm {
namespace {

[[noreturn]] void fail(const char* field, double value, const char* what) {
  std::ostringstream msg;
  msg << "reference." << field << " " << what << ", got " << value;
  throw std::invalid_argument(msg.str());
}

}  // namespace

void SCurveSpec::validate() const {
  if (!std::isfinite(final_angle) || final_angle == 0.0)
    fail("final_angle", final_angle, "must be finite and non-zero");
  if (!std::isfinite(rest_before) || rest_before < 0.0)
    fail("rest_before", rest_before, "must be finite and >= 0");
  if (!std::isfinite(accel_time) || accel_time <= 0.0)
    fail("accel_time", accel_time, "must be finite and > 0");
  if (!std::isfinite(duration) || duration <= 0.0)
    fail("duration", duration, "must be finite and > 0");
  if (rest_before + 2.0 * accel_time > duration)
    fail("duration", duration, "must be at least rest_before + 2 accel_time");
}

double sCurveAngle(const SCurveSpec& s, double t) noexcept {
  const double a = s.final_angle / (s.accel_time * s.accel_time);
  const double t1 = s.rest_before;
  const double t2 = t1 + s.accel_time;
  const double t3 = t2 + s.accel_time;
  if (t <= t1) return 0.0;
  if (t <= t2) return 0.5 * a * (t - t1) * (t - t1);
  if (t <= t3) {
    const double tau = t3 - t;
    return s.final_angle - 0.5 * a * tau * tau;
  }
  return s.final_angle;
}

int trialSamples(double duration, double T) {
  if (!std::isfinite(T) || T <= 0.0) {
    std::ostringstream msg;
    msg << "sample_time must be finite and > 0, got " << T;
    throw std::invalid_argument(msg.str());
  }
  const double n = duration / T;
  const double rounded = std::round(n);
  if (rounded < 1.0 || std::abs(n - rounded) > 1e-9 * std::max(1.0, rounded)) {
    std::ostringstream msg;
    msg.precision(17);
    msg << "sample_time " << T << " does not divide reference.duration " << duration
        << " (duration / sample_time = " << n << ")";
    throw std::invalid_argument(msg.str());
  }
  return static_cast<int>(rounded);
}

SCurve sampleSCurve(const SCurveSpec& spec, double T) {
  spec.validate();
  const int N = trialSamples(spec.duration, T);
  SCurve out;
  out.a = spec.final_angle / (spec.accel_time * spec.accel_time);
  out.angle.resize(N + 1);
  out.velocity.resize(N + 1);
  out.acceleration.resize(N + 1);
  const double t1 = spec.rest_before;
  const double t2 = t1 + spec.accel_time;
  const double t3 = t2 + spec.accel_time;
  for (int k = 0; k <= N; ++k) {
    const double t = k * T;
    out.angle(k) = sCurveAngle(spec, t);
    if (t > t1 && t < t2) {
      out.velocity(k) = out.a * (t - t1);
      out.acceleration(k) = out.a;
    } else if (t >= t2 && t < t3) {
      out.velocity(k) = out.a * (t3 - t);
      out.acceleration(k) = (t > t2) ? -out.a : 0.0;
    } else {
      out.velocity(k) = 0.0;
      out.acceleration(k) = 0.0;
    }
  }
  return out;
}

}  // namespace flexarm
