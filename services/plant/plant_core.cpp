#include "plant/plant_core.hpp"

#include "flexarm_idl/names.hpp"
#include "protocol/record_checks.hpp"

#include <cmath>
#include <exception>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace flexarm::plant {
namespace {

constexpr const char* kControlTopic = "flexarm/trial_control";
constexpr const char* kCommandTopic = "flexarm/command";
constexpr std::size_t kMaxReason = 255;

const char* phaseName(ilc::TrialPhase phase) {
  switch (phase) {
    case ilc::PHASE_IDLE:
      return "IDLE";
    case ilc::PHASE_RESETTING:
      return "RESETTING";
    case ilc::PHASE_READY:
      return "READY";
    case ilc::PHASE_RUNNING:
      return "RUNNING";
    case ilc::PHASE_COMPLETED:
      return "COMPLETED";
    case ilc::PHASE_ABORTED:
      return "ABORTED";
  }
  return "?";
}

using protocol::printed;

std::string seconds(double s) {
  std::ostringstream out;
  out << s << " s";
  return out.str();
}

}  // namespace

const char* clockModeName(ClockMode mode) noexcept {
  return mode == ClockMode::Lockstep ? "lockstep" : "realtime";
}

PlantCore::PlantCore(const PlantCoreSettings& settings, PlantDriver& driver)
    : settings_(settings), driver_(driver), n_(settings.samples) {
  if (settings_.samples <= 0 ||
      static_cast<std::uint64_t>(settings_.samples) + 1 > ilc::kMaxTrialSamples) {
    std::ostringstream msg;
    msg << "PlantCore: samples must be in 1 .. " << ilc::kMaxTrialSamples - 1 << ", got "
        << settings_.samples;
    throw std::invalid_argument(msg.str());
  }
  if (settings_.identification_samples < 0 ||
      static_cast<std::uint64_t>(settings_.identification_samples) + 1 > ilc::kMaxTrialSamples) {
    std::ostringstream msg;
    msg << "PlantCore: identification_samples must be in 0 .. " << ilc::kMaxTrialSamples - 1
        << ", got " << settings_.identification_samples;
    throw std::invalid_argument(msg.str());
  }
}

ilc::TrialState PlantCore::state(ilc::TrialPhase phase, std::uint32_t index) const {
  ilc::TrialState s;
  s.plant_id(settings_.plant_id);
  s.trial(trial_);
  s.attempt(attempt_);
  s.phase(phase);
  s.index(index);
  return s;
}

Rejection PlantCore::reject(const std::string& topic, const std::string& field,
                            const std::string& value, const std::string& why) const {
  return Rejection{topic, field, value, why};
}

// A control of another attempt than the plant's: field "attempt" when it names the plant's
// trial, "trial" otherwise; `why` names both.
Rejection PlantCore::attemptRejection(const ilc::TrialControl& c, const std::string& why) const {
  const bool same_trial = c.trial() == trial_;
  return reject(kControlTopic, same_trial ? "attempt" : "trial",
                same_trial ? std::to_string(c.attempt()) : std::to_string(c.trial()),
                "trial " + std::to_string(c.trial()) + " attempt " + std::to_string(c.attempt()) +
                    ": " + why);
}

ControlResult PlantCore::onControl(const ilc::TrialControl& c, std::uint64_t now_ns) {
  ControlResult result;
  using Kind = ControlResult::Kind;
  if (c.plant_id() != settings_.plant_id) {
    result.kind = Kind::kOtherPlant;
    return result;
  }
  const std::int32_t k = c.trial();
  const bool trial_command = c.command() == ilc::TRIAL_RESET || c.command() == ilc::TRIAL_START;
  const bool identification = k == kIdentificationTrial && settings_.identification_samples > 0;
  const int n = identification ? settings_.identification_samples : settings_.samples;
  if (trial_command) {
    if (k < 0 && !identification) {
      result.kind = Kind::kRejected;
      result.rejection =
          reject(kControlTopic, "trial", std::to_string(k),
                 k == kIdentificationTrial
                     ? "this plant runs no identification trial (identification duration unusable)"
                     : "must be >= 0");
      return result;
    }
    if (auto bad = protocol::checkTrialControl(c, static_cast<std::uint32_t>(n))) {
      result.kind = Kind::kRejected;
      if (bad->field == "samples")
        bad->why = std::string("the plant runs N = ") + std::to_string(n) +
                   (identification ? " for the identification trial" : "");
      result.rejection = Rejection{kControlTopic, bad->field, bad->value, bad->why};
      return result;
    }
    switch (follower_.observe(c.plant_id(), k, c.attempt())) {
      case protocol::Follow::kStale:
        result.kind = Kind::kRejected;
        result.rejection = attemptRejection(
            c, "stale: " + protocol::toString(*follower_.current()) + " is current");
        return result;
      case protocol::Follow::kCurrent:
        // The attempt under way or over: a RESET sent again before the supervisor saw READY
        // comes late, START again is a duplicate. Neither restarts the attempt (a repeat is
        // a new attempt).
        if (started_ && *started_ == protocol::AttemptId{k, c.attempt()}) {
          result.kind = Kind::kIgnored;
          return result;
        }
        break;
      default:
        break;
    }
  }

  switch (c.command()) {
    case ilc::TRIAL_RESET: {
      if (running())
        result.out = endTrial(ilc::TRIAL_ABORTED,
                              "reset to trial " + std::to_string(k) + " attempt " +
                                  std::to_string(c.attempt()) + " while running",
                              now_ns);
      held_.reset();
      awaiting_ = false;
      index_ = 0;
      trial_ = k;
      attempt_ = c.attempt();
      follower_.follow({k, c.attempt()});
      n_ = n;
      try {
        driver_.reset(k);
      } catch (const std::exception& e) {
        phase_ = ilc::PHASE_IDLE;
        result.kind = Kind::kRejected;
        result.rejection = reject(kControlTopic, "command", "TRIAL_RESET",
                                  std::string("reset failed: ") + e.what());
        result.out.states.push_back(state(ilc::PHASE_IDLE, 0));
        return result;
      }
      phase_ = ilc::PHASE_READY;
      result.kind = Kind::kReset;
      result.out.states.push_back(state(ilc::PHASE_READY, 0));
      return result;
    }
    case ilc::TRIAL_START: {
      if (phase_ != ilc::PHASE_READY || trial_ != k || attempt_ != c.attempt()) {
        result.kind = Kind::kRejected;
        std::string why = "the plant is not reset for this attempt (";
        why += phaseName(phase_);
        if (follower_.current()) why += " " + protocol::toString(*follower_.current());
        why += ")";
        result.rejection = attemptRejection(c, why);
        return result;
      }
      started_ = protocol::AttemptId{k, c.attempt()};
      phase_ = ilc::PHASE_RUNNING;
      index_ = 0;
      awaiting_ = false;
      missed_ = 0;
      missed_in_row_ = 0;
      previous_u_ = 0.0;
      held_.reset();
      record_ = ilc::PlantTrial{};
      record_.plant_id(settings_.plant_id);
      record_.trial(k);
      record_.attempt(attempt_);
      record_.start_ns(now_ns);
      const auto size = static_cast<std::size_t>(n_);
      record_.theta_m().reserve(size + 1);
      record_.arm_acc().reserve(size + 1);
      record_.theta_a_encoder().reserve(size + 1);
      record_.u().reserve(size);
      result.kind = Kind::kStarted;
      result.out.states.push_back(state(ilc::PHASE_RUNNING, 0));
      return result;
    }
    case ilc::TRIAL_STOP:
    case ilc::TRIAL_ABORT: {
      if (!running() || trial_ != k || attempt_ != c.attempt()) {
        result.kind = Kind::kIgnored;
        return result;
      }
      result.kind = Kind::kEnded;
      result.out = endTrial(ilc::TRIAL_ABORTED,
                            c.command() == ilc::TRIAL_STOP ? "stopped by the supervisor"
                                                           : "aborted by the supervisor",
                            now_ns);
      return result;
    }
    case ilc::EXPERIMENT_DONE: {
      if (running())
        result.out =
            endTrial(ilc::TRIAL_ABORTED, "experiment done while the trial was running", now_ns);
      done_ = true;
      driver_.stop();
      result.kind = Kind::kExperimentDone;
      return result;
    }
  }
  result.kind = Kind::kRejected;
  result.rejection =
      reject(kControlTopic, "command", std::to_string(static_cast<std::uint32_t>(c.command())),
             "unknown command");
  return result;
}

SampleResult PlantCore::nextSample(std::uint64_t now_ns) {
  SampleResult result;
  if (!wantsSample()) return result;
  PlantReading r;
  try {
    r = driver_.read();
  } catch (const std::exception& e) {
    result.out =
        endTrial(ilc::TRIAL_ABORTED,
                 "sensor read failed at t = " + std::to_string(index_) + ": " + e.what(), now_ns);
    return result;
  }
  const std::pair<const char*, double> values[] = {
      {"theta_m", r.theta_m}, {"arm_acc", r.arm_acc}, {"theta_a_encoder", r.theta_a_encoder}};
  for (const auto& [name, value] : values) {
    if (!std::isfinite(value)) {
      result.out = endTrial(ilc::TRIAL_ABORTED,
                            std::string("sensor ") + name + " = " + printed(value) +
                                " at t = " + std::to_string(index_),
                            now_ns);
      return result;
    }
  }
  record_.theta_m().push_back(r.theta_m);
  record_.arm_acc().push_back(r.arm_acc);
  record_.theta_a_encoder().push_back(r.theta_a_encoder);

  ilc::SensorSample s;
  s.plant_id(settings_.plant_id);
  s.trial(trial_);
  s.attempt(attempt_);
  s.index(index_);
  s.stamp_ns(now_ns);
  sample_stamp_ns_ = now_ns;
  s.theta_m(r.theta_m);
  s.arm_acc(r.arm_acc);
  s.theta_a_encoder(r.theta_a_encoder);
  result.sample = s;

  if (index_ == static_cast<std::uint32_t>(n_))
    result.out = endTrial(ilc::TRIAL_COMPLETED, "", now_ns);
  else
    awaiting_ = true;
  return result;
}

std::optional<Publications> PlantCore::write(double u, std::uint64_t now_ns) {
  double applied = 0.0;
  try {
    applied = driver_.write(u);
  } catch (const std::exception& e) {
    return endTrial(ilc::TRIAL_ABORTED,
                    "actuator write failed at t = " + std::to_string(index_) + ": " + e.what(),
                    now_ns);
  }
  record_.u().push_back(applied);
  previous_u_ = u;
  held_.reset();
  awaiting_ = false;
  ++index_;
  return std::nullopt;
}

CommandResult PlantCore::onCommand(const ilc::ActuatorCommand& c, std::uint64_t now_ns) {
  CommandResult result;
  using Kind = CommandResult::Kind;
  if (c.plant_id() != settings_.plant_id) {
    result.kind = Kind::kOtherPlant;
    return result;
  }
  result.kind = Kind::kRejected;
  if (!running()) {
    std::string why = "no trial is running";
    if (trial_ >= 0)
      why += std::string(" (trial ") + std::to_string(trial_) + " " + phaseName(phase_) + ")";
    result.rejection = reject(kCommandTopic, "trial", std::to_string(c.trial()), why);
    return result;
  }
  if (c.trial() != trial_) {
    result.rejection = reject(kCommandTopic, "trial", std::to_string(c.trial()),
                              "trial " + std::to_string(trial_) + " is running");
    return result;
  }
  if (c.attempt() != attempt_) {
    result.rejection = reject(kCommandTopic, "attempt", std::to_string(c.attempt()),
                              "attempt " + std::to_string(attempt_) + " of trial " +
                                  std::to_string(trial_) + " is running");
    return result;
  }
  if (!awaiting_ || c.index() != index_) {
    std::string why;
    if (c.index() < index_)
      why = "late: the plant is at sample " + std::to_string(index_);
    else if (awaiting_)
      why = "the plant waits for index " + std::to_string(index_);
    else
      why = "ahead: sample " + std::to_string(index_) + " is not taken yet";
    result.rejection = reject(kCommandTopic, "index", std::to_string(c.index()), why);
    return result;
  }
  // A command answers one sample: the controller copies the sample's stamp. The controller's
  // stale-timeout 0 V (stamp 0) and anything else answer no sample the plant took, so they are
  // never applied in place of the answer: in lockstep the plant keeps waiting (and aborts at
  // its command timeout), in realtime the apply point counts a miss. This keeps a lockstep run
  // exactly repeatable however slowly the machine runs.
  if (c.sensor_stamp_ns() != sample_stamp_ns_) {
    result.rejection = reject(
        kCommandTopic, "sensor_stamp_ns", std::to_string(c.sensor_stamp_ns()),
        "answers no sample: sample " + std::to_string(index_) + " was stamped " +
            std::to_string(sample_stamp_ns_) +
            (c.sensor_stamp_ns() == 0 ? " (0: the controller's stale-timeout command)" : ""));
    return result;
  }
  const std::pair<const char*, double> fields[] = {
      {"u", c.u()}, {"u_fb", c.u_fb()}, {"u_ilc", c.u_ilc()}};
  for (const auto& [name, value] : fields) {
    if (!std::isfinite(value)) {
      result.rejection = reject(kCommandTopic, name, printed(value), "not finite");
      return result;
    }
  }
  if (settings_.clock == ClockMode::Realtime) {
    if (held_) {
      result.rejection = reject(kCommandTopic, "index", std::to_string(c.index()),
                                "a command for this index was already accepted");
      return result;
    }
    held_ = c.u();
    result.kind = Kind::kAccepted;
    return result;
  }
  result.kind = Kind::kAccepted;
  if (auto ended = write(c.u(), now_ns)) result.out = std::move(*ended);
  return result;
}

ApplyResult PlantCore::applyPoint(std::uint64_t now_ns) {
  ApplyResult result;
  if (!awaitingCommand()) return result;
  result.missed = !held_;
  double u = held_ ? *held_ : previous_u_;
  missed_in_row_ = result.missed ? missed_in_row_ + 1 : 0;
  if (result.missed) ++missed_;
  const bool give_up =
      settings_.max_missed_in_row > 0 && missed_in_row_ >= settings_.max_missed_in_row;
  if (give_up) u = 0.0;
  const std::uint32_t t = index_;
  if (auto ended = write(u, now_ns)) {
    result.out = std::move(*ended);
    return result;
  }
  if (give_up) {
    result.applied = 0.0;
    result.out =
        endTrial(ilc::TRIAL_ABORTED,
                 "no command for " + std::to_string(missed_in_row_) +
                     " samples in a row (up to t = " + std::to_string(t) + "): 0 V applied",
                 now_ns);
    return result;
  }
  result.applied = record_.u().back();
  return result;
}

Publications PlantCore::commandTimeout(std::uint64_t now_ns, double timeout_s) {
  if (!awaitingCommand()) return {};
  return endTrial(ilc::TRIAL_ABORTED,
                  "no command for t = " + std::to_string(index_) + " within " + seconds(timeout_s),
                  now_ns);
}

Publications PlantCore::abort(const std::string& reason, std::uint64_t now_ns) {
  if (!running()) return {};
  return endTrial(ilc::TRIAL_ABORTED, reason, now_ns);
}

Publications PlantCore::endTrial(ilc::TrialOutcome outcome, const std::string& reason,
                                 std::uint64_t now_ns) {
  const bool completed = outcome == ilc::TRIAL_COMPLETED;
  record_.outcome(outcome);
  record_.end_ns(now_ns);
  record_.missed_commands(missed_);
  record_.reason(reason.size() > kMaxReason ? reason.substr(0, kMaxReason) : reason);
  phase_ = completed ? ilc::PHASE_COMPLETED : ilc::PHASE_ABORTED;
  awaiting_ = false;
  held_.reset();
  driver_.stop();

  Publications out;
  out.trial = std::move(record_);
  record_ = ilc::PlantTrial{};
  out.states.push_back(state(phase_, completed ? static_cast<std::uint32_t>(n_) : index_));
  return out;
}

}  // namespace flexarm::plant
