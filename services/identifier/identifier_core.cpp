#include "identifier/identifier_core.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "identification/prbs_signal.hpp"
#include "protocol/record_checks.hpp"
#include "protocol/trial_control.hpp"

namespace flexarm::identifier {
namespace {

using protocol::printed;

std::uint64_t toNs(double seconds) {
  return seconds > 0.0 ? static_cast<std::uint64_t>(std::llround(seconds * 1e9)) : 0;
}

}  // namespace

IdentifierCore::IdentifierCore(const ExperimentConfig& cfg, const IdentifierSettings& settings)
    : settings_(settings),
      n_(cfg.identificationSamples()),
      T_(cfg.sample_time),
      kp_(cfg.identification.mode == "closed_loop" ? cfg.identification.kp : 0.0),
      u_max_(cfg.controller.u_max),
      stale_ns_(toNs(cfg.controller.stale_timeout)),
      prbs_(PrbsSignal::sequence(
          PrbsSpec{cfg.identification.amplitude, cfg.identification.change_probability,
                   cfg.identification.seed},
          n_)) {
  if (settings_.max_repeats < 0)
    throw std::invalid_argument("IdentifierCore: max_repeats must be >= 0, got " +
                                std::to_string(settings_.max_repeats));
  if (!(settings_.ready_timeout > 0.0) || !(settings_.trial_timeout > 0.0))
    throw std::invalid_argument("IdentifierCore: timeouts must be > 0");
}

void IdentifierCore::reject(const char* topic, std::string field, std::string value,
                            std::string why) {
  rejected_ = true;
  rejection_ = Rejection{topic, std::move(field), std::move(value), std::move(why)};
}

ilc::TrialControl IdentifierCore::control(ilc::TrialCommandKind kind) const {
  return protocol::trialControl(settings_.plant_id,
                                protocol::AttemptId{kIdentificationTrial, attempt()}, kind,
                                static_cast<std::uint32_t>(n_));
}

void IdentifierCore::enter(State s, double now) {
  state_ = s;
  entered_ = now;
}

void IdentifierCore::onStatus(const ilc::ServiceStatus& s) {
  if (s.plant_id() == settings_.plant_id) roles_seen_.insert(static_cast<int>(s.role()));
}

void IdentifierCore::onTrialState(const ilc::TrialState& s) {
  if (s.plant_id() == settings_.plant_id && s.trial() == kIdentificationTrial &&
      s.attempt() == attempt())
    plant_state_ = s;
}

ilc::ActuatorCommand IdentifierCore::command(std::uint32_t t, double theta_m,
                                             std::uint64_t stamp_ns) const {
  const double u_prbs = prbs_(static_cast<Eigen::Index>(t));
  const double u_fb = -kp_ * theta_m;
  ilc::ActuatorCommand c;
  c.plant_id(settings_.plant_id);
  c.trial(kIdentificationTrial);
  c.attempt(attempt());
  c.index(t);
  c.sensor_stamp_ns(stamp_ns);
  c.u_ilc(u_prbs);
  c.u_fb(u_fb);
  c.u(std::clamp(u_prbs + u_fb, -u_max_, u_max_));
  return c;
}

std::optional<ilc::ActuatorCommand> IdentifierCore::onSensor(const ilc::SensorSample& s,
                                                             std::uint64_t now_ns) {
  rejected_ = false;
  if (s.plant_id() != settings_.plant_id || s.trial() != kIdentificationTrial) {
    return std::nullopt;  // another plant or trial
  }
  // Malformed (attempt 0, index beyond N_id, a value not finite) whenever it comes.
  if (auto r = protocol::checkSensorSample(s, static_cast<std::uint32_t>(n_))) {
    rejected_ = true;
    rejection_ = std::move(*r);
    return std::nullopt;
  }
  if (s.attempt() != attempt() || state_ != State::kRunning) {
    return std::nullopt;  // another attempt (an earlier one's samples), or not running
  }
  const std::uint32_t t = s.index();
  if (t + 1 == next_ && t < static_cast<std::uint32_t>(n_) && last_sample_ && s == *last_sample_) {
    last_rx_ns_ = now_ns;  // the same sample again (a lockstep re-send): the same command
    return command(t, s.theta_m(), s.stamp_ns());
  }
  if (t < next_) {
    reject(protocol::topic::kSensor, "index", std::to_string(t),
           "duplicate or out of order: expected " + std::to_string(next_) + " or later");
    return std::nullopt;
  }
  last_rx_ns_ = now_ns;
  last_theta_m_ = s.theta_m();
  last_sample_ = s;
  stale_sent_ = false;
  next_ = t + 1;
  if (t == static_cast<std::uint32_t>(n_)) return std::nullopt;
  return command(t, s.theta_m(), s.stamp_ns());
}

std::optional<ilc::ActuatorCommand> IdentifierCore::staleCommand(std::uint64_t now_ns) noexcept {
  if (state_ != State::kRunning || stale_ns_ == 0 || stale_sent_ || next_ == 0 ||
      next_ >= static_cast<std::uint32_t>(n_) || now_ns <= last_rx_ns_ + stale_ns_) {
    return std::nullopt;
  }
  stale_sent_ = true;
  return command(next_, last_theta_m_, 0);
}

std::optional<Rejection> IdentifierCore::onPlantTrial(const ilc::PlantTrial& t) {
  if (t.plant_id() != settings_.plant_id || t.trial() != kIdentificationTrial) {
    return std::nullopt;  // another plant or trial
  }
  // Malformed whenever it comes: attempt 0, an unknown outcome, a completed record without
  // N_id + 1 samples and N_id inputs (an aborted one: more), a value that is not finite.
  if (auto r = protocol::checkPlantTrial(t, static_cast<std::uint32_t>(n_))) return r;
  if (t.attempt() != attempt() || state_ != State::kRunning) {
    return std::nullopt;  // another attempt (an earlier one's record), or not running
  }
  // A completed record is this attempt's only once it has answered sample N_id - 1 (an
  // identifier restarted while the plant keeps an earlier run's record of the same number).
  if (t.outcome() == ilc::TRIAL_COMPLETED && next_ < static_cast<std::uint32_t>(n_))
    return std::nullopt;
  plant_trial_ = t;
  return std::nullopt;
}

void IdentifierCore::repeatOrFail(Action& a, double now, const std::string& why) {
  if (attempt_ >= settings_.max_repeats) {
    failure_ = "identification trial: " + why + " (after " + std::to_string(attempt_) + " repeats)";
    a.log.push_back("giving up: " + failure_);
    enter(State::kFailed, now);
    return;
  }
  ++attempt_;
  a.log.push_back("identification trial: " + why + "; repeating (attempt " +
                  std::to_string(attempt_ + 1) + ")");
  plant_state_.reset();
  plant_trial_.reset();
  a.control = control(ilc::TRIAL_RESET);
  enter(State::kResetting, now);
}

IdentifierCore::Action IdentifierCore::step(double now) {
  Action a;
  if (entered_ < 0.0) entered_ = now;
  const double waited = now - entered_;
  switch (state_) {
    case State::kWaitServices: {
      const bool plant = roles_seen_.count(ilc::ROLE_PLANT) != 0;
      const bool recorder =
          !settings_.wait_for_recorder || roles_seen_.count(ilc::ROLE_RECORDER) != 0;
      if (plant && recorder) {
        std::ostringstream line;
        line << "identification: " << n_ << " samples at T = " << T_ << " s (" << n_ * T_ << " s), "
             << (kp_ > 0.0 ? "closed loop" : "open loop");
        a.log.push_back(line.str());
        a.control = control(ilc::TRIAL_RESET);
        enter(State::kResetting, now);
      } else if (waited > settings_.ready_timeout) {
        failure_ = std::string("services not up after ") + printed(settings_.ready_timeout) +
                   " s: " + (plant ? "" : "plant ") + (recorder ? "" : "recorder");
        a.log.push_back(failure_);
        enter(State::kFailed, now);
      }
      break;
    }
    case State::kResetting: {
      if (plant_state_ && plant_state_->phase() == ilc::PHASE_READY) {
        next_ = 0;
        last_sample_.reset();
        stale_sent_ = false;
        plant_trial_.reset();
        a.control = control(ilc::TRIAL_START);
        enter(State::kRunning, now);
      } else if (waited > settings_.ready_timeout) {
        repeatOrFail(a, now, "the plant did not report READY for trial -1");
      }
      break;
    }
    case State::kRunning: {
      if (plant_trial_) {
        if (plant_trial_->outcome() != ilc::TRIAL_COMPLETED) {
          repeatOrFail(a, now, "aborted by the plant: " + plant_trial_->reason().to_string());
          break;
        }
        const auto n = static_cast<Eigen::Index>(n_);
        record_.T = T_;
        record_.u = Eigen::Map<const Eigen::VectorXd>(plant_trial_->u().data(), n);
        record_.y = Eigen::Map<const Eigen::VectorXd>(plant_trial_->theta_m().data(), n);
        a.log.push_back("identification trial completed: " + std::to_string(n_) + " samples, " +
                        std::to_string(plant_trial_->missed_commands()) + " missed commands");
        enter(State::kDone, now);
      } else if (waited > settings_.trial_timeout) {
        repeatOrFail(a, now, "no trial record after " + printed(settings_.trial_timeout) + " s");
      }
      break;
    }
    case State::kDone:
    case State::kFailed:
      break;
  }
  return a;
}

}  // namespace flexarm::identifier
