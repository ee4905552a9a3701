#include "controller/controller_core.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <new>
#include <utility>

#include "protocol/record_checks.hpp"
#include "reference/s_curve.hpp"

namespace flexarm::controller {
namespace {

template <class Int>
std::string text(Int v) {
  return std::to_string(v);
}

std::uint64_t toNs(double seconds) {
  return seconds > 0.0 ? static_cast<std::uint64_t>(std::llround(seconds * 1e9)) : 0;
}

}  // namespace

ControllerCore::ControllerCore(const ExperimentConfig& cfg, std::uint32_t plant_id)
    : plant_id_(plant_id),
      n_(static_cast<std::uint32_t>(cfg.trialSamples())),
      sample_time_(cfg.sample_time),
      u_max_(cfg.controller.u_max),
      du_max_(cfg.controller.du_max),
      ilc_max_(cfg.controller.ilcLimit()),
      ilc_max_key_(cfg.controller.ilcLimitKey()),
      stale_ns_(toNs(cfg.controller.stale_timeout)),
      lqg_(designLqg(cfg.model, cfg.sample_time, cfg.lqg)),
      ref_(sampleSCurve(cfg.reference, cfg.sample_time).angle),
      active_u_(n_, 0.0) {}

void ControllerCore::ignore() noexcept {
  last_ = Disposition::kIgnored;
  ++ignored_;
}

void ControllerCore::reject(std::string field, std::string value, std::string why) {
  last_ = Disposition::kRejected;
  rejection_.field = std::move(field);
  rejection_.value = std::move(value);
  rejection_.why = std::move(why);
}

void ControllerCore::resetFor(std::int32_t trial, std::uint32_t attempt) noexcept {
  lqg_.reset();
  trial_ = trial;
  attempt_ = attempt;
  follower_.follow({trial, attempt});
  phase_ = Phase::kIdle;
  next_ = 0;
  last_u_ = 0.0;
  last_sample_.reset();
  last_command_.reset();
  stale_sent_ = false;
}

// The trial's first sample: bind its input (zeros when none is held) and forget inputs of
// earlier iterations, which no later trial can use.
void ControllerCore::begin() noexcept {
  summary_ = TrialSummary{};
  summary_.trial = trial_;
  summary_.attempt = attempt_;
  summary_ready_ = false;
  const auto it = inputs_.find(trial_);
  if (it != inputs_.end()) {
    std::copy(it->second.begin(), it->second.end(), active_u_.begin());
  } else {
    std::fill(active_u_.begin(), active_u_.end(), 0.0);
    summary_.zero_input = true;
    without_input_notice_ = true;
  }
  inputs_.erase(inputs_.begin(), inputs_.lower_bound(trial_));
  phase_ = Phase::kRunning;
}

ilc::ActuatorCommand ControllerCore::answer(const ilc::SensorSample& sample) noexcept {
  const std::uint32_t t = sample.index();
  // Samples next_ .. t-1 were lost: predict through them without a measurement.
  for (; next_ < t; ++next_) {
    const double predicted = lqg_.design().C.dot(lqg_.stateEstimate());
    lqg_.step(predicted, ref_(next_), active_u_[next_]);
    ++summary_.lost;
  }
  const double u_ilc = active_u_[t];
  const LqgController::Step step = lqg_.step(sample.theta_m(), ref_(t), u_ilc);
  const double wanted = step.u_fb + u_ilc;
  const double bounded = std::clamp(wanted, -u_max_, u_max_);
  if (bounded != wanted) ++summary_.clamped;
  const double u = std::clamp(bounded, last_u_ - du_max_, last_u_ + du_max_);
  if (u != bounded) ++summary_.rate_limited;
  last_u_ = u;
  ++summary_.answered;
  next_ = t + 1;

  ilc::ActuatorCommand cmd;
  cmd.plant_id(plant_id_);
  cmd.trial(trial_);
  cmd.attempt(attempt_);
  cmd.index(t);
  cmd.sensor_stamp_ns(sample.stamp_ns());
  cmd.u_fb(step.u_fb);
  cmd.u_ilc(u_ilc);
  cmd.u(u);
  last_sample_ = sample;
  last_command_ = cmd;
  return cmd;
}

std::optional<ilc::ActuatorCommand> ControllerCore::onSensor(const ilc::SensorSample& sample,
                                                             std::uint64_t received_ns) {
  if (sample.plant_id() != plant_id_ || sample.trial() < 0) {
    ignore();  // another plant, or a trial outside the experiment (identification)
    return std::nullopt;
  }
  if (auto bad = protocol::checkSensorSample(sample, n_)) {
    reject(std::move(bad->field), std::move(bad->value), std::move(bad->why));
    return std::nullopt;
  }
  const std::uint32_t t = sample.index();
  const std::int32_t k = sample.trial();
  switch (follower_.observe(plant_id_, k, sample.attempt())) {
    case protocol::Follow::kCurrent:
      break;
    case protocol::Follow::kNewer:
      if (t != 0) {
        // Its observer has not seen samples 0 .. t-1 of that attempt (a controller started
        // while it ran): answering would give other commands than an undisturbed run. The
        // plant times out (lockstep) or misses (realtime) and the supervisor repeats the trial.
        reject("index", text(t),
               protocol::toString({k, sample.attempt()}) +
                   " was not followed from its sample 0: not answered");
        return std::nullopt;
      }
      resetFor(k, sample.attempt());  // its sample 0 begins the attempt, as its RESET would
      break;
    case protocol::Follow::kStale:
      ignore();  // an earlier attempt's sample, late
      return std::nullopt;
    case protocol::Follow::kAhead:
      reject("trial", text(k),
             "more than one trial ahead of " + protocol::toString(*follower_.current()));
      return std::nullopt;
    case protocol::Follow::kOtherPlant:
    case protocol::Follow::kInvalid:  // (checkSensorSample refuses attempt 0)
      ignore();
      return std::nullopt;
  }
  switch (phase_) {
    case Phase::kStopped:
      reject("trial", text(k), "the trial was stopped");
      return std::nullopt;
    case Phase::kFinished:
      reject("index", text(t), "trial " + text(k) + " already ended with sample N");
      return std::nullopt;
    case Phase::kIdle:
      if (t != 0) {
        // Its observer has not seen samples 0 .. t-1 (a controller started while the trial
        // ran): answering would give other commands than an undisturbed run. The plant times
        // out (lockstep) or misses (realtime) and the supervisor repeats the trial.
        reject("index", text(t),
               "trial " + text(k) + " was not followed from its sample 0: not answered");
        return std::nullopt;
      }
      begin();
      break;
    case Phase::kRunning:
      break;
  }
  if (t < next_ && last_sample_ && sample == *last_sample_) {
    last_ = Disposition::kUsed;  // the same sample again: the same answer
    last_rx_ns_ = received_ns;
    stale_sent_ = false;
    ++summary_.answered_again;
    return last_command_;
  }
  if (t < next_) {
    reject("index", text(t), "duplicate or out of order: expected " + text(next_) + " or later");
    return std::nullopt;
  }
  last_ = Disposition::kUsed;
  last_rx_ns_ = received_ns;
  stale_sent_ = false;
  if (t == n_) {
    summary_.lost += n_ - next_;
    next_ = n_ + 1;
    phase_ = Phase::kFinished;
    summary_ready_ = true;
    return std::nullopt;
  }
  return answer(sample);
}

Disposition ControllerCore::onIlcInput(const ilc::IlcInput& input) {
  if (input.plant_id() != plant_id_) {
    ignore();
    return last_;
  }
  if (auto bad = protocol::checkIlcInput(input, n_, sample_time_, ilc_max_, ilc_max_key_)) {
    reject(std::move(bad->field), std::move(bad->value), std::move(bad->why));
    return last_;
  }
  if (trial_ >= 0 && input.iteration() < trial_) {
    ignore();  // stale: an earlier trial's input (history replayed after a restart), counted
    ++stale_inputs_;
    return last_;
  }
  if (trial_ >= 0 && input.iteration() > trial_ + kInputsAhead) {
    reject("iteration", text(input.iteration()),
           "more than " + text(kInputsAhead) + " iterations ahead: trial " + text(trial_) +
               " is current");
    return last_;
  }
  const std::vector<double>& u = input.u();
  inputs_[input.iteration()] = u;
  // Bounded whatever arrives before the first trial control: the newest inputs are kept.
  while (inputs_.size() > static_cast<std::size_t>(kInputsAhead) + 1)
    inputs_.erase(inputs_.begin());
  last_ = Disposition::kUsed;
  return last_;
}

Disposition ControllerCore::onControl(const ilc::TrialControl& control) {
  if (control.plant_id() != plant_id_) {
    ignore();
    return last_;
  }
  const std::int32_t k = control.trial();
  if (k < 0) {
    ignore();  // a trial outside the experiment (identification): not the controller's
    return last_;
  }
  if (auto bad = protocol::checkTrialControl(control, n_)) {
    reject(std::move(bad->field), std::move(bad->value), std::move(bad->why));
    return last_;
  }
  const protocol::AttemptId id{k, control.attempt()};
  switch (control.command()) {
    case ilc::TRIAL_RESET:
    case ilc::TRIAL_START:
      switch (follower_.observe(plant_id_, k, control.attempt())) {
        case protocol::Follow::kNewer:
        case protocol::Follow::kAhead:  // the supervisor may move on by more than one trial
          resetFor(k, control.attempt());
          break;
        case protocol::Follow::kCurrent:
          // The attempt followed now (its RESET before its START, or taken after its sample
          // 0 began it: control and samples are different topics): nothing to do.
          break;
        case protocol::Follow::kStale:
        case protocol::Follow::kOtherPlant:
        case protocol::Follow::kInvalid:
          ignore();  // an earlier attempt's control: history replayed, or late
          return last_;
      }
      break;
    case ilc::TRIAL_STOP:
    case ilc::TRIAL_ABORT:
      if (follower_.current() && *follower_.current() == id) phase_ = Phase::kStopped;
      break;
    case ilc::EXPERIMENT_DONE:
      phase_ = Phase::kStopped;
      done_ = true;
      break;
    default:
      reject("command", text(static_cast<std::uint32_t>(control.command())), "unknown command");
      return last_;
  }
  last_ = Disposition::kUsed;
  return last_;
}

std::optional<std::uint64_t> ControllerCore::staleDeadline() const noexcept {
  if (stale_ns_ == 0 || phase_ != Phase::kRunning || next_ >= n_ || stale_sent_) {
    return std::nullopt;
  }
  return last_rx_ns_ + stale_ns_;
}

std::optional<ilc::ActuatorCommand> ControllerCore::staleCommand(std::uint64_t now_ns) noexcept {
  const std::optional<std::uint64_t> deadline = staleDeadline();
  if (!deadline || now_ns <= *deadline) return std::nullopt;
  stale_sent_ = true;
  ilc::ActuatorCommand cmd;
  cmd.plant_id(plant_id_);
  cmd.trial(trial_);
  cmd.attempt(attempt_);
  cmd.index(next_);
  cmd.sensor_stamp_ns(0);
  cmd.u_fb(0.0);
  cmd.u_ilc(0.0);
  cmd.u(0.0);
  return cmd;
}

std::int32_t ControllerCore::readyTrial() const noexcept {
  if (trial_ < 0) return inputs_.empty() ? -1 : inputs_.rbegin()->first;
  // An input held ahead of the next trial says nothing about the next one.
  const auto above = inputs_.upper_bound(trial_ + 1);
  return above == inputs_.begin() ? -1 : std::prev(above)->first;
}

std::optional<std::int32_t> ControllerCore::takeTrialWithoutInput() noexcept {
  if (!without_input_notice_) return std::nullopt;
  without_input_notice_ = false;
  return summary_.trial;
}

std::optional<TrialSummary> ControllerCore::takeFinishedTrial() noexcept {
  if (!summary_ready_) return std::nullopt;
  summary_ready_ = false;
  return summary_;
}

}  // namespace flexarm::controller
