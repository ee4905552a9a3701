#include "supervisor/supervisor_core.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "flexarm_idl/names.hpp"
#include "ilc/trial_metrics.hpp"
#include "protocol/record_checks.hpp"
#include "protocol/trial_control.hpp"

namespace flexarm::supervisor {
namespace {

constexpr ilc::ServiceRole kNeeded[] = {ilc::ROLE_PLANT, ilc::ROLE_CONTROLLER, ilc::ROLE_ESTIMATOR,
                                        ilc::ROLE_LEARNER, ilc::ROLE_RECORDER};

Eigen::VectorXd asVector(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

bool known(const char* enum_name) { return std::string(enum_name) != "unknown"; }

Rejection rejection(const char* topic, std::string field, std::string value, std::string why) {
  return Rejection{topic, std::move(field), std::move(value), std::move(why)};
}

using protocol::printed;

constexpr const char* kStatusTopic = "flexarm/status";
constexpr const char* kStateTopic = "flexarm/trial_state";
constexpr const char* kPlantTrialTopic = "flexarm/plant_trial";
constexpr const char* kEstimateTrialTopic = "flexarm/estimate_trial";
constexpr const char* kIlcInputTopic = "flexarm/ilc_input";

}  // namespace

SupervisorCore::SupervisorCore(const SupervisorSettings& settings, Eigen::VectorXd reference)
    : settings_(settings), reference_(std::move(reference)) {
  if (reference_.size() != settings_.samples + 1) {
    std::ostringstream msg;
    msg << "SupervisorCore: reference has " << reference_.size()
        << " samples, expected N + 1 = " << settings_.samples + 1;
    throw std::invalid_argument(msg.str());
  }
  if (settings_.iterations < 0)
    throw std::invalid_argument("SupervisorCore: iterations must be >= 0, got " +
                                std::to_string(settings_.iterations));
  if (!std::isfinite(settings_.ready_timeout) || settings_.ready_timeout <= 0.0)
    throw std::invalid_argument("SupervisorCore: ready_timeout must be finite and > 0, got " +
                                printed(settings_.ready_timeout));
  if (!std::isfinite(settings_.start_delay) || settings_.start_delay < 0.0)
    throw std::invalid_argument("SupervisorCore: start_delay must be finite and >= 0, got " +
                                printed(settings_.start_delay));
}

std::optional<Rejection> SupervisorCore::currentAttempt(const char* topic, std::int32_t trial,
                                                        std::uint32_t attempt, bool& stale) {
  stale = false;
  const protocol::AttemptId id{trial, attempt};
  const protocol::AttemptId current{trial_, wireAttempt()};
  if (id == current) return std::nullopt;
  if (id < current) {
    // An earlier attempt's message (a late record or state, e.g. of the attempt its own RESET
    // aborted; the transient-local history of an earlier trial): counted, not an error.
    stale = true;
    ++stale_;
    return std::nullopt;
  }
  return rejection(topic, trial == trial_ ? "attempt" : "trial",
                   std::to_string(trial == trial_ ? static_cast<std::int64_t>(attempt) : trial),
                   "ahead of the attempt under way, " + protocol::toString(current) +
                       " (attempts are numbered by this supervisor)");
}

std::optional<Rejection> SupervisorCore::onStatus(const ilc::ServiceStatus& s, double now) {
  if (s.plant_id() != settings_.plant_id) return std::nullopt;
  if (!known(ilc::name(s.role()))) {
    return rejection(kStatusTopic, "role", std::to_string(static_cast<std::uint32_t>(s.role())),
                     "unknown role");
  }
  if (s.ready_trial() < -1 || s.ready_trial() > lastTrial() + 1) {
    return rejection(kStatusTopic, "ready_trial", std::to_string(s.ready_trial()),
                     "outside -1 .. " + std::string(settings_.adjoint_trials ? "2K" : "K") +
                         " + 1 = " + std::to_string(lastTrial() + 1));
  }
  const int role = static_cast<int>(s.role());
  const auto previous = ready_.find(role);
  // A restarted plant lost its READY; a restarted controller loses only a trial that runs.
  const bool lost =
      (s.role() == ilc::ROLE_PLANT && (state_ == State::kResetting || state_ == State::kRunning)) ||
      (s.role() == ilc::ROLE_CONTROLLER && state_ == State::kRunning);
  if (lost && previous != ready_.end() && s.ready_trial() < previous->second) {
    restarted_ = std::string(ilc::name(s.role())) + " restarted (ready_trial " +
                 std::to_string(previous->second) + " -> " + std::to_string(s.ready_trial()) + ")";
  }
  ready_[role] = s.ready_trial();
  followed_[role] = protocol::AttemptId{s.followed_trial(), s.followed_attempt()};
  if (now >= 0.0) last_seen_[role] = now;
  return std::nullopt;
}

std::optional<Rejection> SupervisorCore::onTrialState(const ilc::TrialState& s) {
  if (s.plant_id() != settings_.plant_id || s.trial() < 0) return std::nullopt;
  if (auto r = protocol::checkTrialState(s, static_cast<std::uint32_t>(settings_.samples)))
    return r;
  bool stale = false;
  if (auto r = currentAttempt(kStateTopic, s.trial(), s.attempt(), stale)) return r;
  if (!stale) plant_state_ = s;
  return std::nullopt;
}

std::optional<Rejection> SupervisorCore::onPlantTrial(const ilc::PlantTrial& t) {
  if (t.plant_id() != settings_.plant_id || t.trial() < 0) return std::nullopt;
  if (auto r = protocol::checkPlantTrial(t, static_cast<std::uint32_t>(settings_.samples)))
    return r;
  bool stale = false;
  if (auto r = currentAttempt(kPlantTrialTopic, t.trial(), t.attempt(), stale)) return r;
  if (!stale) plant_trial_ = t;
  return std::nullopt;
}

std::optional<Rejection> SupervisorCore::onEstimateTrial(const ilc::EstimateTrial& t) {
  if (t.plant_id() != settings_.plant_id || t.trial() < 0) return std::nullopt;
  if (auto r = protocol::checkEstimateTrial(t, static_cast<std::uint32_t>(settings_.samples)))
    return r;
  bool stale = false;
  if (auto r = currentAttempt(kEstimateTrialTopic, t.trial(), t.attempt(), stale)) return r;
  if (!stale) estimate_trial_ = t;
  return std::nullopt;
}

std::optional<Rejection> SupervisorCore::onIlcInput(const ilc::IlcInput& in) {
  if (in.plant_id() != settings_.plant_id) return std::nullopt;
  if (!known(ilc::name(in.purpose())))
    return rejection(kIlcInputTopic, "purpose",
                     std::to_string(static_cast<std::uint32_t>(in.purpose())), "unknown purpose");
  if (in.iteration() < 0 || in.iteration() > lastTrial() + 1)
    return rejection(kIlcInputTopic, "iteration", std::to_string(in.iteration()),
                     "outside the run's trials 0 .. " + std::to_string(lastTrial() + 1));
  if (auto r = protocol::checkPurpose(kIlcInputTopic, in.iteration(), in.purpose(),
                                      in.learning_iteration(), "learning_iteration"))
    return r;
  if (in.purpose() == ilc::TRIAL_ADJOINT && !settings_.adjoint_trials)
    return rejection(kIlcInputTopic, "purpose", "adjoint",
                     "this run's law has no adjoint trials (ilc.law is not model_free)");
  requests_[in.iteration()] = Request{in.purpose(), in.learning_iteration()};
  return std::nullopt;
}

std::int32_t SupervisorCore::ready(ilc::ServiceRole role) const {
  const auto it = ready_.find(static_cast<int>(role));
  return it == ready_.end() ? std::numeric_limits<std::int32_t>::min() : it->second;
}

bool SupervisorCore::follows(ilc::ServiceRole role, const protocol::AttemptId& id) const {
  const auto it = followed_.find(static_cast<int>(role));
  return it != followed_.end() && it->second == id;
}

ilc::TrialControl SupervisorCore::control(ilc::TrialCommandKind kind) const {
  return protocol::trialControl(settings_.plant_id, protocol::AttemptId{trial_, wireAttempt()},
                                kind, static_cast<std::uint32_t>(settings_.samples), purpose_,
                                iteration_);
}

void SupervisorCore::enter(State s, double now) {
  state_ = s;
  if (s == State::kResetting) last_reset_ = now;
  entered_ = now;
}

void SupervisorCore::repeatOrFail(Action& a, double now, const std::string& why) {
  if (attempt_ >= settings_.max_repeats) {
    failure_ = "trial " + std::to_string(trial_) + ": " + why + " (after " +
               std::to_string(attempt_) + " repeats)";
    a.log.push_back("giving up: " + failure_);
    enter(State::kFailed, now);
    return;
  }
  ++attempt_;
  ++repeats_total_;
  a.log.push_back("trial " + std::to_string(trial_) + ": " + why + "; repeating (attempt " +
                  std::to_string(wireAttempt()) + ")");
  plant_trial_.reset();
  estimate_trial_.reset();
  plant_state_.reset();  // READY must come from the plant after this RESET
  a.control = control(ilc::TRIAL_RESET);
  enter(State::kResetting, now);
}

SupervisorCore::Action SupervisorCore::step(double now) {
  Action a;
  if (entered_ < 0.0) entered_ = now;
  // Liveliness: a needed service silent for liveliness_timeout is away; hold until it is
  // back (the time away does not count against any timeout).
  if (state_ != State::kWaitServices && state_ != State::kDone && state_ != State::kFailed) {
    std::string away;
    for (ilc::ServiceRole r : kNeeded) {
      const auto it = last_seen_.find(static_cast<int>(r));
      if (it != last_seen_.end() && now - it->second > settings_.liveliness_timeout)
        away += std::string(away.empty() ? "" : ", ") + ilc::name(r);
    }
    if (!away.empty()) {
      if (!holding_)
        a.log.push_back("holding: no status from " + away + " for " +
                        printed(settings_.liveliness_timeout) + " s");
      holding_ = true;
      entered_ = now;
      return a;
    }
    if (holding_) a.log.push_back("every service is back; going on");
    holding_ = false;
  }
  if (restarted_ && (state_ == State::kResetting || state_ == State::kRunning)) {
    const std::string why = *restarted_;
    restarted_.reset();
    repeatOrFail(a, now, why);
    return a;
  }
  restarted_.reset();
  const double waited = now - entered_;
  switch (state_) {
    case State::kWaitServices: {
      std::string missing;
      for (ilc::ServiceRole r : kNeeded)
        if (ready(r) == std::numeric_limits<std::int32_t>::min())
          missing += std::string(missing.empty() ? "" : ", ") + ilc::name(r);
      if (missing.empty() && !services_up_at_) {
        services_up_at_ = now;
        if (settings_.start_delay > 0.0)
          a.log.push_back("all services up; trial 0 in " + printed(settings_.start_delay) + " s");
      }
      if (missing.empty() && now - *services_up_at_ >= settings_.start_delay) {
        a.log.push_back("all services up; starting trial 0 of " + std::to_string(lastTrial()) +
                        (settings_.adjoint_trials
                             ? " (" + std::to_string(settings_.iterations) +
                                   " learning iterations, each with an adjoint trial)"
                             : std::string()));
        a.control = control(ilc::TRIAL_RESET);
        enter(State::kResetting, now);
      } else if (waited > settings_.ready_timeout) {
        failure_ = "services not up after " + printed(settings_.ready_timeout) + " s: " + missing;
        a.log.push_back(failure_);
        enter(State::kFailed, now);
      }
      break;
    }
    case State::kResetting: {
      const bool plant_ready = plant_state_ && plant_state_->trial() == trial_ &&
                               plant_state_->phase() == ilc::PHASE_READY;
      const protocol::AttemptId id{trial_, wireAttempt()};
      const bool followed = follows(ilc::ROLE_CONTROLLER, id) && follows(ilc::ROLE_ESTIMATOR, id);
      if (plant_ready && followed && ready(ilc::ROLE_CONTROLLER) >= trial_ &&
          ready(ilc::ROLE_ESTIMATOR) >= trial_) {
        a.control = control(ilc::TRIAL_START);
        enter(State::kRunning, now);
      } else if ((!plant_ready || !followed) && now - last_reset_ >= settings_.reset_resend) {
        // The plant reads trial_control VOLATILE (a restarted plant replays nothing): a RESET
        // it missed (not matched yet, restarted since) is sent again; so is one a controller
        // or an estimator does not report to follow (a RESET again of the attempt it is
        // reset for changes nothing in a service).
        a.control = control(ilc::TRIAL_RESET);
        last_reset_ = now;
      } else if (waited > settings_.ready_timeout) {
        std::ostringstream why;
        why << "not ready after " << settings_.ready_timeout << " s (plant "
            << (plant_ready ? "ready" : "not ready") << ", controller holds input "
            << ready(ilc::ROLE_CONTROLLER) << ", estimator " << ready(ilc::ROLE_ESTIMATOR)
            << "; attempt " << protocol::toString(id) << " followed by: controller "
            << (follows(ilc::ROLE_CONTROLLER, id) ? "yes" : "no") << ", estimator "
            << (follows(ilc::ROLE_ESTIMATOR, id) ? "yes" : "no") << ")";
        repeatOrFail(a, now, why.str());
      }
      break;
    }
    case State::kRunning: {
      if (plant_trial_) {
        if (plant_trial_->outcome() != ilc::TRIAL_COMPLETED) {
          repeatOrFail(a, now, "aborted by the plant: " + plant_trial_->reason().to_string());
        } else {
          enter(State::kFinishing, now);
          return step(now);
        }
      } else if (waited > settings_.trial_timeout) {
        repeatOrFail(a, now,
                     "no trial record after " + std::to_string(settings_.trial_timeout) + " s");
      }
      break;
    }
    case State::kFinishing: {
      if (estimate_trial_) {
        TrialProgress p;
        p.trial = trial_;
        p.purpose = purpose_;
        p.iteration = iteration_;
        p.attempt = static_cast<int>(wireAttempt());
        const Eigen::VectorXd enc = asVector(plant_trial_->theta_a_encoder());
        const Eigen::VectorXd est = asVector(estimate_trial_->theta_a_hat());
        p.max_error_encoder = trialErrors(reference_, enc).max_abs;
        p.max_error_estimate = trialErrors(reference_, est).max_abs;
        if (trial_ == 0) trial0_error_ = p.max_error_encoder;
        p.ratio = trial0_error_ ? p.max_error_encoder / *trial0_error_ : std::nan("");
        char line[240];
        char what[80] = "";
        if (settings_.adjoint_trials)
          std::snprintf(what, sizeof what,
                        purpose_ == ilc::TRIAL_ADJOINT ? " (adjoint trial of iteration %d)"
                                                       : " (iteration %d)",
                        iteration_);
        std::snprintf(line, sizeof line,
                      "trial %d of %d%s: max|e| %.4e rad (arm encoder), %.4e rad (estimate), "
                      "%.2f %% of trial 0",
                      trial_, lastTrial(), what, p.max_error_encoder, p.max_error_estimate,
                      100.0 * p.ratio);
        a.log.push_back(line);
        a.progress = p;
        finished_.push_back(p);
        const bool last = purpose_ == ilc::TRIAL_LEARNING && iteration_ >= settings_.iterations;
        enter(last ? State::kWaitRecorder : State::kWaitInput, now);
      } else if (waited > settings_.record_timeout) {
        repeatOrFail(a, now,
                     "no estimate record after " + std::to_string(settings_.record_timeout) + " s");
      }
      break;
    }
    case State::kWaitInput: {
      // The next trial starts when the controller holds U(k+1) and the recorder has stored
      // trial k: a plant that dies later cannot take trial k's records with it (they exist
      // only in its writers' history until the recorder has them). A recorder that has not
      // confirmed within record_timeout is waited for no longer (one log line).
      const bool held = ready(ilc::ROLE_CONTROLLER) >= trial_ + 1;
      const bool stored = ready(ilc::ROLE_RECORDER) >= trial_;
      // The learner's request for trial k + 1 must follow the sequence: with adjoint trials,
      // after the learning trial of iteration i comes its adjoint trial, and after that the
      // learning trial of i + 1; without, the learning trial of i + 1, which is then not
      // waited for (a request is checked when it has come).
      const auto req = requests_.find(trial_ + 1);
      const Request next = settings_.adjoint_trials && purpose_ == ilc::TRIAL_LEARNING
                               ? Request{ilc::TRIAL_ADJOINT, iteration_}
                               : Request{ilc::TRIAL_LEARNING, iteration_ + 1};
      bool in_sequence = !settings_.adjoint_trials;
      if (req != requests_.end()) {
        const Request& r = req->second;
        const bool adjoint_next = r.purpose == ilc::TRIAL_ADJOINT;
        in_sequence = r.purpose == next.purpose && r.iteration == next.iteration;
        if (!in_sequence && !mismatch_logged_) {
          a.log.push_back("the learner asks for trial " + std::to_string(trial_ + 1) + " as " +
                          (adjoint_next ? "the adjoint" : "the learning") + " trial of iteration " +
                          std::to_string(r.iteration) + ", out of sequence after the " +
                          ilc::name(purpose_) + " trial of iteration " +
                          std::to_string(iteration_) + "; waiting for another request");
          mismatch_logged_ = true;
        }
      }
      const bool input = held && in_sequence;
      if (input && (stored || waited > settings_.record_timeout)) {
        if (!stored)
          a.log.push_back("recorder has not confirmed trial " + std::to_string(trial_) + " after " +
                          printed(settings_.record_timeout) + " s; going on");
        ++trial_;
        attempt_ = 0;
        purpose_ = next.purpose;
        iteration_ = next.iteration;
        mismatch_logged_ = false;
        plant_trial_.reset();
        estimate_trial_.reset();
        a.control = control(ilc::TRIAL_RESET);
        enter(State::kResetting, now);
      } else if (!input && waited > settings_.record_timeout) {
        finished_.pop_back();
        repeatOrFail(a, now, "no ILC input for the next trial (refused by the learner?)");
      }
      break;
    }
    case State::kWaitRecorder: {
      if (ready(ilc::ROLE_RECORDER) >= trial_ || waited > settings_.record_timeout) {
        if (ready(ilc::ROLE_RECORDER) < trial_)
          a.log.push_back("recorder has not confirmed trial " + std::to_string(trial_) +
                          "; finishing anyway");
        a.control = control(ilc::EXPERIMENT_DONE);
        a.log.push_back("experiment done: " + std::to_string(finished_.size()) + " trials, " +
                        std::to_string(repeats_total_) + " repeated");
        enter(State::kDone, now);
      }
      break;
    }
    case State::kDone:
    case State::kFailed:
      break;
  }
  return a;
}

}  // namespace flexarm::supervisor
