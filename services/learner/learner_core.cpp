#include "learner/learner_core.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <utility>

#include "config/experiment_design.hpp"
#include "protocol/record_checks.hpp"

namespace flexarm::learner {
namespace {

using protocol::printed;

Outcome refusal(std::string field, std::string value, std::string why) {
  Outcome out;
  out.disposition = Disposition::kRefused;
  out.field = std::move(field);
  out.value = std::move(value);
  out.why = std::move(why);
  return out;
}

// A malformed record: dropped, and what the learner holds stays as it was.
Outcome malformed(std::string field, std::string value, std::string why) {
  Outcome out = refusal(std::move(field), std::move(value), std::move(why));
  out.disposition = Disposition::kRejected;
  return out;
}

Outcome fromRejection(protocol::Rejection r) {
  return malformed(std::move(r.field), std::move(r.value), std::move(r.why));
}

}  // namespace

const char* toString(Disposition d) noexcept {
  switch (d) {
    case Disposition::kHeld:
      return "held";
    case Disposition::kUpdated:
      return "updated";
    case Disposition::kOtherPlant:
      return "other plant";
    case Disposition::kIgnored:
      return "ignored";
    case Disposition::kStale:
      return "stale";
    case Disposition::kNotLearning:
      return "not a learning trial";
    case Disposition::kRefused:
      return "refused";
    case Disposition::kRejected:
      return "rejected";
  }
  return "?";
}

std::string Outcome::reason() const {
  if (field.empty() && why.empty()) return {};
  return field + " = " + value + ": " + why;
}

std::shared_ptr<const LearnerCore::Design> LearnerCore::design(const ExperimentConfig& cfg) {
  const ExperimentDesign d = designExperiment(cfg);
  auto out = std::make_shared<Design>();
  out->N = d.N;
  out->T = cfg.sample_time;
  out->u_max = cfg.controller.ilcLimit();
  out->u_max_key = cfg.controller.ilcLimitKey();
  out->law = d.learning_law;
  out->ref_out = d.ref_out;
  return out;
}

LearnerCore::LearnerCore(const ExperimentConfig& cfg) : design_(design(cfg)) {
  N_ = design_->N;
  T_ = design_->T;
}

void LearnerCore::addDesign(std::uint32_t plant, const ExperimentConfig& cfg) {
  std::shared_ptr<const Design> d = design(cfg);
  if (d->N != N_ || d->T != T_) {
    throw std::invalid_argument(
        "learner: the design of plant " + std::to_string(plant) +
        " has N = " + std::to_string(d->N) + " samples of T = " + printed(d->T) +
        " s, the learner's N = " + std::to_string(N_) + " of T = " + printed(T_) +
        " s: every plant of one learner runs the same trial length and sample time");
  }
  own_designs_[plant] = std::move(d);
}

const LearnerCore::Design& LearnerCore::designOf(std::uint32_t plant) const noexcept {
  const auto it = own_designs_.find(plant);
  return it != own_designs_.end() ? *it->second : *design_;
}

bool LearnerCore::hasOwnDesign(std::uint32_t plant) const noexcept {
  return own_designs_.count(plant) != 0;
}

ilc::IlcInput LearnerCore::message(std::uint32_t plant, std::int32_t trial,
                                   const Eigen::VectorXd& u, ilc::TrialPurpose purpose,
                                   std::int32_t learning_iteration) const {
  ilc::IlcInput msg;
  msg.plant_id(plant);
  msg.iteration(trial);
  msg.sample_time(T_);
  msg.u(std::vector<double>(u.data(), u.data() + u.size()));
  msg.purpose(purpose);
  msg.learning_iteration(learning_iteration);
  return msg;
}

ilc::IlcInput LearnerCore::initialInput(std::uint32_t plant) {
  PlantState& s = plants_[plant];
  s = PlantState{};
  s.U = Eigen::VectorXd::Zero(N_);
  return message(plant, 0, s.U, ilc::TRIAL_LEARNING, 0);
}

ilc::IlcInput LearnerCore::resume(std::uint32_t plant, std::int32_t iteration,
                                  const Eigen::VectorXd& U, ilc::TrialPurpose purpose,
                                  std::int32_t learning_iteration, const Eigen::VectorXd& E) {
  if (iteration < 0)
    throw std::invalid_argument("learner resume: iteration = " + std::to_string(iteration) +
                                ": must be >= 0");
  if (learning_iteration < 0) learning_iteration = iteration;
  const bool adjoint = purpose == ilc::TRIAL_ADJOINT;
  if (auto bad = protocol::checkPurpose("learner state", iteration, purpose, learning_iteration,
                                        "learning_iteration"))
    throw std::invalid_argument("learner resume: " + bad->field + " = " + bad->value + ": " +
                                bad->why);
  if (U.size() != N_)
    throw std::invalid_argument("learner resume: U has " + std::to_string(U.size()) +
                                " values, expected N = " + std::to_string(N_));
  const Design& d = designOf(plant);
  for (Eigen::Index t = 0; t < U.size(); ++t) {
    if (!std::isfinite(U(t)) || std::abs(U(t)) > d.u_max)
      throw std::invalid_argument("learner resume: u[" + std::to_string(t) +
                                  "] = " + std::to_string(U(t)) + ": not finite or beyond " +
                                  d.u_max_key + " = " + std::to_string(d.u_max));
  }
  Eigen::VectorXd u = U;
  if (adjoint) {
    if (!d.law->adjointTrials())
      throw std::invalid_argument(
          "learner resume: purpose = adjoint: the learning law has no adjoint trials");
    if (E.size() != N_ || !E.allFinite())
      throw std::invalid_argument("learner resume: E has " + std::to_string(E.size()) +
                                  " values (or one not finite), expected N = " +
                                  std::to_string(N_) + " finite values for an adjoint trial");
    TrialData data;
    data.U = U;
    data.E = E;
    u = d.law->adjointInput(data);
  }
  PlantState& s = plants_[plant];
  s = PlantState{};
  s.iteration = iteration;
  s.purpose = purpose;
  s.learning_iteration = learning_iteration;
  s.U = U;
  if (adjoint) s.pending_E = E;
  return message(plant, iteration, u, purpose, learning_iteration);
}

std::vector<std::uint32_t> LearnerCore::plants() const {
  std::vector<std::uint32_t> out;
  out.reserve(plants_.size());
  for (const auto& kv : plants_) out.push_back(kv.first);
  return out;
}

std::int32_t LearnerCore::iteration(std::uint32_t plant) const noexcept {
  const auto it = plants_.find(plant);
  return it == plants_.end() ? -1 : it->second.iteration;
}

Eigen::VectorXd LearnerCore::input(std::uint32_t plant) const {
  const auto it = plants_.find(plant);
  return it == plants_.end() ? Eigen::VectorXd() : it->second.U;
}

ilc::TrialPurpose LearnerCore::purpose(std::uint32_t plant) const noexcept {
  const auto it = plants_.find(plant);
  return it == plants_.end() ? ilc::TRIAL_LEARNING : it->second.purpose;
}

std::int32_t LearnerCore::learningIteration(std::uint32_t plant) const noexcept {
  const auto it = plants_.find(plant);
  return it == plants_.end() ? -1 : it->second.learning_iteration;
}

Eigen::VectorXd LearnerCore::pendingError(std::uint32_t plant) const {
  const auto it = plants_.find(plant);
  return it == plants_.end() ? Eigen::VectorXd() : it->second.pending_E;
}

LearnerCore::PlantState* LearnerCore::stateFor(std::uint32_t plant, std::int32_t trial,
                                               std::uint32_t attempt, Outcome& out) {
  const auto it = plants_.find(plant);
  if (it == plants_.end()) {
    out.disposition = Disposition::kOtherPlant;
    out.field = "plant_id";
    out.value = std::to_string(plant);
    out.why = "not served";
    return nullptr;
  }
  PlantState& s = it->second;
  if (trial < 0) {
    out.disposition = Disposition::kNotLearning;
    out.field = "trial";
    out.value = std::to_string(trial);
    out.why = "not a learning trial (identification)";
    return nullptr;
  }
  const bool earlier_trial = trial < s.iteration;
  if (earlier_trial || (trial == s.iteration && attempt <= s.consumed_attempt) ||
      (trial == s.iteration && attempt < s.held_attempt)) {
    out.disposition = Disposition::kStale;
    out.field = earlier_trial ? "trial" : "attempt";
    out.value = earlier_trial ? std::to_string(trial) : std::to_string(attempt);
    out.why = earlier_trial
                  ? "an earlier trial: the current iteration is " + std::to_string(s.iteration)
                  : "an earlier attempt at trial " + std::to_string(trial) +
                        " than the one held or learnt from";
    return nullptr;
  }
  if (trial > s.iteration) {
    out.disposition = Disposition::kIgnored;
    out.field = "trial";
    out.value = std::to_string(trial);
    out.why = "future: the current iteration is " + std::to_string(s.iteration);
    return nullptr;
  }
  return &s;
}

void LearnerCore::hold(PlantState& s, std::uint32_t attempt) {
  if (attempt != s.held_attempt) {
    // A newer attempt at the trial (a repeat): what was held of the older one goes.
    s.plant_trial.reset();
    s.estimate_trial.reset();
    s.held_attempt = attempt;
  }
}

Outcome LearnerCore::onPlantTrial(const ilc::PlantTrial& trial,
                                  std::chrono::steady_clock::time_point received) {
  Outcome out;
  if (auto bad = protocol::checkPlantTrial(trial, static_cast<std::uint32_t>(N_))) {
    // (another plant's, or the identification trial's with its own N, is not checked here)
    if (serves(trial.plant_id()) && trial.trial() >= 0) return fromRejection(std::move(*bad));
  }
  PlantState* s = stateFor(trial.plant_id(), trial.trial(), trial.attempt(), out);
  if (s == nullptr) return out;
  hold(*s, trial.attempt());
  if (trial.outcome() != ilc::TRIAL_COMPLETED) {
    // Well formed, but an aborted attempt teaches nothing: the supervisor repeats the trial.
    s->plant_trial.reset();
    s->estimate_trial.reset();
    s->consumed_attempt = trial.attempt();
    const std::string reason = trial.reason().to_string();
    return refusal("outcome", "TRIAL_ABORTED",
                   reason.empty() ? std::string("trial aborted") : "trial aborted: " + reason);
  }
  s->plant_trial = trial;
  if (!s->estimate_trial) return out;  // kHeld
  return tryUpdate(trial.plant_id(), *s, received);
}

Outcome LearnerCore::onEstimateTrial(const ilc::EstimateTrial& estimate,
                                     std::chrono::steady_clock::time_point received) {
  Outcome out;
  if (auto bad = protocol::checkEstimateTrial(estimate, static_cast<std::uint32_t>(N_))) {
    if (serves(estimate.plant_id()) && estimate.trial() >= 0) {
      Outcome r = fromRejection(std::move(*bad));
      if (r.field.rfind("theta_a_hat", 0) == 0)
        r.missing.assign(estimate.missing().begin(), estimate.missing().end());
      return r;
    }
  }
  PlantState* s = stateFor(estimate.plant_id(), estimate.trial(), estimate.attempt(), out);
  if (s == nullptr) return out;
  hold(*s, estimate.attempt());
  s->estimate_trial = estimate;
  if (!s->plant_trial) {
    out.missing.assign(estimate.missing().begin(), estimate.missing().end());
    return out;  // kHeld
  }
  return tryUpdate(estimate.plant_id(), *s, received);
}

Outcome LearnerCore::tryUpdate(std::uint32_t plant, PlantState& s,
                               std::chrono::steady_clock::time_point received) {
  // The pair is used up whatever happens next: a refusal means trial k is run again (as a
  // newer attempt; a record of this one again is stale).
  const ilc::EstimateTrial estimate = std::move(*s.estimate_trial);
  const std::uint64_t trial_end_ns = s.plant_trial->end_ns();
  const std::vector<double>& applied = s.plant_trial->u();  // N values, checked on arrival
  TrialData data;
  data.U = s.U;
  data.applied =
      Eigen::Map<const Eigen::VectorXd>(applied.data(), static_cast<Eigen::Index>(applied.size()));
  s.plant_trial.reset();
  s.estimate_trial.reset();
  s.consumed_attempt = s.held_attempt;
  s.held_attempt = 0;
  const std::vector<double>& hat = estimate.theta_a_hat();
  std::vector<std::uint32_t> missing(estimate.missing().begin(), estimate.missing().end());

  // E_k(t) = r(t) - theta_a_hat(t), t = 1 .. N  (hat has N + 1 entries, checked on arrival).
  const Design& d = designOf(plant);
  const Eigen::Map<const Eigen::VectorXd> hat_out(hat.data() + 1, N_);
  const bool adjoint_trial = s.purpose == ilc::TRIAL_ADJOINT;
  const bool ask_adjoint = !adjoint_trial && d.law->adjointTrials();
  Eigen::VectorXd next;
  if (adjoint_trial) {
    // The records of the adjoint trial: E of the learning trial before it is held.
    data.E = s.pending_E;
    data.adjoint_E = d.ref_out - hat_out;
    next = d.law->next(data);
  } else {
    data.E = d.ref_out - hat_out;
    next = ask_adjoint ? d.law->adjointInput(data) : d.law->next(data);
  }

  auto refuse = [&missing](std::string field, std::string value, std::string why) {
    Outcome r = refusal(std::move(field), std::move(value), std::move(why));
    r.missing = missing;
    return r;
  };
  const char* what = ask_adjoint ? "u_adjoint" : "u_next";
  if (next.size() != N_) {
    return refuse(std::string(what) + ".size", std::to_string(next.size()),
                  "the ILC update returned no input of length N = " + std::to_string(N_));
  }
  for (Eigen::Index i = 0; i < next.size(); ++i) {
    const std::string field = std::string(what) + "[" + std::to_string(i) + "]";
    if (!std::isfinite(next(i))) return refuse(field, printed(next(i)), "not finite");
    if (std::abs(next(i)) > d.u_max) {
      return refuse(field, printed(next(i)),
                    std::string("|u| exceeds ") + d.u_max_key + " = " + printed(d.u_max));
    }
  }

  ++s.iteration;
  s.consumed_attempt = 0;
  if (ask_adjoint) {
    s.pending_E = std::move(data.E);
    s.purpose = ilc::TRIAL_ADJOINT;
  } else {
    s.U = next;
    s.pending_E.resize(0);
    s.purpose = ilc::TRIAL_LEARNING;
    ++s.learning_iteration;
  }
  ilc::IlcInput msg = message(plant, s.iteration, next, s.purpose, s.learning_iteration);
  Outcome out;
  out.missing = std::move(missing);
  out.disposition = Disposition::kUpdated;
  out.input = std::move(msg);
  out.trial_end_ns = trial_end_ns;
  out.update_time = std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::steady_clock::now() - received);
  return out;
}

}  // namespace flexarm::learner
