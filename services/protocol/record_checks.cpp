#include "protocol/record_checks.hpp"

#include <cmath>
#include <cstddef>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "flexarm_idl/names.hpp"

namespace flexarm::protocol {
namespace {

constexpr double kSampleTimeTolerance = 1e-12;  // [s], IlcInput.sample_time against T

bool known(const char* enum_name) { return std::string(enum_name) != "unknown"; }

template <class Enum>
std::string number(Enum e) {
  return std::to_string(static_cast<std::uint32_t>(e));
}

Rejection rejection(const char* topic, std::string field, std::string value, std::string why) {
  return Rejection{topic, std::move(field), std::move(value), std::move(why)};
}

std::string indexed(const char* name, std::size_t i) {
  return std::string(name) + "[" + std::to_string(i) + "]";
}

// "N + 1 = 376" / "N = 375": how a length is named in the messages.
std::string lengthText(std::size_t length, std::uint32_t n) {
  return (length == static_cast<std::size_t>(n) ? "N = " : "N + 1 = ") + std::to_string(length);
}

std::optional<Rejection> checkAttempt(const char* topic, std::uint32_t attempt) {
  if (attempt == 0) return rejection(topic, "attempt", "0", "attempts start at 1");
  return std::nullopt;
}

std::optional<Rejection> checkFinite(const char* topic, const char* name, double v) {
  if (!std::isfinite(v)) return rejection(topic, name, printed(v), "not finite");
  return std::nullopt;
}

// `length` values exactly (at_most: no more than that), each finite.
std::optional<Rejection> checkSeries(const char* topic, const char* name,
                                     const std::vector<double>& v, std::size_t length,
                                     std::uint32_t n, bool at_most = false) {
  if (at_most ? v.size() > length : v.size() != length) {
    return rejection(
        topic, std::string(name) + ".size", std::to_string(v.size()),
        std::string(at_most ? "expected at most " : "expected ") + lengthText(length, n));
  }
  for (std::size_t t = 0; t < v.size(); ++t) {
    if (!std::isfinite(v[t]))
      return rejection(topic, indexed(name, t), printed(v[t]), "not finite");
  }
  return std::nullopt;
}

// A sample index of a trial of N: 0 .. N.
std::optional<Rejection> checkSampleIndex(const char* topic, std::uint32_t index, std::uint32_t n) {
  if (index > n) {
    return rejection(topic, "index", std::to_string(index),
                     "beyond the trial's last sample N = " + std::to_string(n));
  }
  return std::nullopt;
}

}  // namespace

std::optional<Rejection> checkPlantTrial(const ilc::PlantTrial& m, std::uint32_t n) {
  const char* topic = topic::kPlantTrial;
  if (auto r = checkAttempt(topic, m.attempt())) return r;
  if (!known(ilc::name(m.outcome()))) {
    return rejection(topic, "outcome", number(m.outcome()), "unknown outcome");
  }
  // A completed trial has every sample; an aborted one has those it got to.
  const bool aborted = m.outcome() == ilc::TRIAL_ABORTED;
  const std::size_t samples = static_cast<std::size_t>(n) + 1;
  const std::pair<const char*, const std::vector<double>*> series[] = {
      {"theta_m", &m.theta_m()},
      {"arm_acc", &m.arm_acc()},
      {"theta_a_encoder", &m.theta_a_encoder()},
      {"u", &m.u()}};
  for (const auto& [name, v] : series) {
    const std::size_t length = v == &m.u() ? samples - 1 : samples;
    if (auto r = checkSeries(topic, name, *v, length, n, aborted)) return r;
  }
  return std::nullopt;
}

std::optional<Rejection> checkEstimateTrial(const ilc::EstimateTrial& m, std::uint32_t n) {
  const char* topic = topic::kEstimateTrial;
  if (auto r = checkAttempt(topic, m.attempt())) return r;
  const std::size_t samples = static_cast<std::size_t>(n) + 1;
  if (auto r = checkSeries(topic, "theta_a_hat", m.theta_a_hat(), samples, n)) return r;
  const std::vector<std::uint32_t>& missing = m.missing();
  if (missing.size() > samples) {
    return rejection(topic, "missing.size", std::to_string(missing.size()),
                     "more than N + 1 = " + std::to_string(samples) + " indices");
  }
  for (std::size_t i = 0; i < missing.size(); ++i) {
    if (missing[i] > n) {
      return rejection(topic, indexed("missing", i), std::to_string(missing[i]),
                       "beyond the trial's last sample N = " + std::to_string(n));
    }
    if (i > 0 && missing[i] <= missing[i - 1]) {
      return rejection(topic, indexed("missing", i), std::to_string(missing[i]),
                       "not above the previous index " + std::to_string(missing[i - 1]));
    }
  }
  return std::nullopt;
}

std::optional<Rejection> checkCommandTrial(const ilc::CommandTrial& m, std::uint32_t n) {
  const char* topic = topic::kCommandTrial;
  if (auto r = checkAttempt(topic, m.attempt())) return r;
  const std::pair<const char*, std::size_t> sizes[] = {
      {"sensor_stamp_ns", m.sensor_stamp_ns().size()},
      {"u_fb", m.u_fb().size()},
      {"u_ilc", m.u_ilc().size()},
      {"u", m.u().size()}};
  for (const auto& [name, size] : sizes) {
    if (size != n) {
      return rejection(topic, std::string(name) + ".size", std::to_string(size),
                       "expected N = " + std::to_string(n));
    }
  }
  const std::pair<const char*, const std::vector<double>*> series[] = {
      {"u_fb", &m.u_fb()}, {"u_ilc", &m.u_ilc()}, {"u", &m.u()}};
  for (const auto& [name, v] : series) {
    if (auto r = checkSeries(topic, name, *v, n, n)) return r;
  }
  // 0: no command answered that sample; the others increase with t.
  std::uint64_t previous = 0;
  for (std::size_t t = 0; t < m.sensor_stamp_ns().size(); ++t) {
    const std::uint64_t stamp = m.sensor_stamp_ns()[t];
    if (stamp == 0) continue;
    if (stamp <= previous) {
      return rejection(
          topic, indexed("sensor_stamp_ns", t), std::to_string(stamp),
          "not after the stamp " + std::to_string(previous) + " of an earlier command's sample");
    }
    previous = stamp;
  }
  return std::nullopt;
}

// A trial `trial` >= 0 of `purpose` in learning iteration `iteration`: a learning trial is
// iteration 0 .. trial (trial 0 is iteration 0), an adjoint trial follows a learning trial
// of its iteration (0 .. trial - 1).
std::optional<Rejection> checkPurpose(const char* topic, std::int32_t trial,
                                      ilc::TrialPurpose purpose, std::int32_t iteration,
                                      const char* field) {
  if (trial < 0) return std::nullopt;
  const bool adjoint = purpose == ilc::TRIAL_ADJOINT;
  if (adjoint && trial == 0)
    return rejection(topic, "purpose", "adjoint", "trial 0 cannot be an adjoint trial");
  const std::int32_t top = adjoint ? trial - 1 : trial;
  if (iteration < 0 || iteration > top || (trial == 0 && iteration != 0)) {
    return rejection(topic, field, std::to_string(iteration),
                     std::string("outside 0 .. ") + std::to_string(top) + " for " +
                         (adjoint ? "an adjoint" : "a learning") + " trial " +
                         std::to_string(trial));
  }
  return std::nullopt;
}

std::optional<Rejection> checkIlcInput(const ilc::IlcInput& m, std::uint32_t n, double T,
                                       double u_max, const char* limit_key) {
  const char* topic = topic::kIlcInput;
  if (m.iteration() < 0) {
    return rejection(topic, "iteration", std::to_string(m.iteration()), "must be >= 0");
  }
  if (!(std::abs(m.sample_time() - T) <= kSampleTimeTolerance)) {
    return rejection(topic, "sample_time", printed(m.sample_time()),
                     "differs from the configured sample time " + printed(T));
  }
  if (!known(ilc::name(m.purpose()))) {
    return rejection(topic, "purpose", number(m.purpose()), "unknown purpose");
  }
  if (auto r = checkPurpose(topic, m.iteration(), m.purpose(), m.learning_iteration(),
                            "learning_iteration"))
    return r;
  if (auto r = checkSeries(topic, "u", m.u(), n, n)) return r;
  for (std::size_t t = 0; t < m.u().size(); ++t) {
    if (std::abs(m.u()[t]) > u_max) {
      return rejection(topic, indexed("u", t), printed(m.u()[t]),
                       std::string("exceeds ") + limit_key + " = " + printed(u_max));
    }
  }
  return std::nullopt;
}

std::optional<Rejection> checkSensorSample(const ilc::SensorSample& m, std::uint32_t n) {
  const char* topic = topic::kSensor;
  if (auto r = checkAttempt(topic, m.attempt())) return r;
  if (auto r = checkSampleIndex(topic, m.index(), n)) return r;
  if (auto r = checkFinite(topic, "theta_m", m.theta_m())) return r;
  if (auto r = checkFinite(topic, "arm_acc", m.arm_acc())) return r;
  return checkFinite(topic, "theta_a_encoder", m.theta_a_encoder());
}

std::optional<Rejection> checkActuatorCommand(const ilc::ActuatorCommand& m, std::uint32_t n) {
  const char* topic = topic::kCommand;
  if (auto r = checkAttempt(topic, m.attempt())) return r;
  // The command for sample t is applied over [t, t + 1): sample N has none.
  if (m.index() >= n) {
    return rejection(topic, "index", std::to_string(m.index()),
                     "beyond the trial's last command, for sample N - 1 = " +
                         std::to_string(static_cast<std::int64_t>(n) - 1));
  }
  if (auto r = checkFinite(topic, "u_fb", m.u_fb())) return r;
  if (auto r = checkFinite(topic, "u_ilc", m.u_ilc())) return r;
  return checkFinite(topic, "u", m.u());
}

std::optional<Rejection> checkArmAngleEstimate(const ilc::ArmAngleEstimate& m, std::uint32_t n) {
  const char* topic = topic::kArmEstimate;
  if (auto r = checkAttempt(topic, m.attempt())) return r;
  if (auto r = checkSampleIndex(topic, m.index(), n)) return r;
  return checkFinite(topic, "theta_a_hat", m.theta_a_hat());
}

std::optional<Rejection> checkTrialControl(const ilc::TrialControl& m, std::uint32_t n) {
  const char* topic = topic::kTrialControl;
  if (!known(ilc::name(m.command()))) {
    return rejection(topic, "command", number(m.command()), "unknown command");
  }
  const bool trial_command = m.command() == ilc::TRIAL_RESET || m.command() == ilc::TRIAL_START;
  if (!trial_command) return std::nullopt;
  if (auto r = checkAttempt(topic, m.attempt())) return r;
  if (m.samples() != n) {
    return rejection(topic, "samples", std::to_string(m.samples()),
                     "expected N = " + std::to_string(n));
  }
  if (!known(ilc::name(m.purpose()))) {
    return rejection(topic, "purpose", number(m.purpose()), "unknown purpose");
  }
  if (m.trial() < 0) {
    if (m.purpose() != ilc::TRIAL_LEARNING)
      return rejection(topic, "purpose", ilc::name(m.purpose()),
                       "the identification trial (trial < 0) has no adjoint");
    return std::nullopt;
  }
  return checkPurpose(topic, m.trial(), m.purpose(), m.iteration(), "iteration");
}

std::optional<Rejection> checkTrialState(const ilc::TrialState& m, std::uint32_t n) {
  const char* topic = topic::kTrialState;
  if (!known(ilc::name(m.phase()))) {
    return rejection(topic, "phase", number(m.phase()), "unknown phase");
  }
  if (m.phase() != ilc::PHASE_IDLE) {
    if (auto r = checkAttempt(topic, m.attempt())) return r;
  }
  return checkSampleIndex(topic, m.index(), n);
}

}  // namespace flexarm::protocol
