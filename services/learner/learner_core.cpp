#include "learner/learner_core.hpp"

#include <cmath>
#include <sstream>
#include <utility>

#include "ilc/experiment_design.hpp"

namespace flexarm::learner {
namespace {

std::string printed(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

Outcome refusal(std::string field, std::string value, std::string why) {
  Outcome out;
  out.disposition = Disposition::kRefused;
  out.field = std::move(field);
  out.value = std::move(value);
  out.why = std::move(why);
  return out;
}

// Refuses a vector of the wrong length or with a non-finite entry; nullopt when it is fine.
std::optional<Outcome> checkVector(const std::vector<double>& v, const char* name,
                                   std::size_t expected, const char* expected_text) {
  if (v.size() != expected) {
    return refusal(std::string(name) + ".size", std::to_string(v.size()),
                   std::string("expected ") + expected_text + " = " + std::to_string(expected));
  }
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) {
      return refusal(std::string(name) + "[" + std::to_string(i) + "]", printed(v[i]),
                     "not finite");
    }
  }
  return std::nullopt;
}

std::optional<Outcome> checkPlantTrial(const ilc::PlantTrial& t, std::size_t N) {
  if (t.outcome() != ilc::TRIAL_COMPLETED) {
    const std::string reason = t.reason().to_string();
    return refusal("outcome", "TRIAL_ABORTED",
                   reason.empty() ? std::string("trial aborted") : "trial aborted: " + reason);
  }
  if (auto r = checkVector(t.theta_m(), "theta_m", N + 1, "N + 1")) return r;
  if (auto r = checkVector(t.arm_acc(), "arm_acc", N + 1, "N + 1")) return r;
  if (auto r = checkVector(t.theta_a_encoder(), "theta_a_encoder", N + 1, "N + 1")) return r;
  if (auto r = checkVector(t.u(), "u", N, "N")) return r;
  return std::nullopt;
}

}  // namespace

const char* toString(Disposition d) noexcept {
  switch (d) {
    case Disposition::kHeld: return "held";
    case Disposition::kUpdated: return "updated";
    case Disposition::kOtherPlant: return "other plant";
    case Disposition::kIgnored: return "ignored";
    case Disposition::kRefused: return "refused";
  }
  return "?";
}

std::string formatIndices(const std::vector<std::uint32_t>& indices, std::size_t max_listed) {
  std::string out;
  for (std::size_t i = 0; i < indices.size() && i < max_listed; ++i) {
    if (i > 0) out += ", ";
    out += std::to_string(indices[i]);
  }
  if (indices.size() > max_listed) {
    out += ", ... (" + std::to_string(indices.size() - max_listed) + " more)";
  }
  return out;
}

std::string Outcome::reason() const {
  if (field.empty() && why.empty()) return {};
  return field + " = " + value + ": " + why;
}

LearnerCore::LearnerCore(const ExperimentConfig& cfg) {
  const ExperimentDesign d = designExperiment(cfg);
  N_ = d.N;
  T_ = cfg.sample_time;
  u_max_ = cfg.controller.u_max;
  ilc_ = d.ilc;
  ref_out_ = d.ref_out;
}

ilc::IlcInput LearnerCore::initialInput(std::uint32_t plant) {
  PlantState& s = plants_[plant];
  s = PlantState{};
  s.U = Eigen::VectorXd::Zero(N_);
  ilc::IlcInput msg;
  msg.plant_id(plant);
  msg.iteration(0);
  msg.sample_time(T_);
  msg.u(std::vector<double>(static_cast<std::size_t>(N_), 0.0));
  return msg;
}

std::int32_t LearnerCore::iteration(std::uint32_t plant) const noexcept {
  const auto it = plants_.find(plant);
  return it == plants_.end() ? -1 : it->second.iteration;
}

Eigen::VectorXd LearnerCore::input(std::uint32_t plant) const {
  const auto it = plants_.find(plant);
  return it == plants_.end() ? Eigen::VectorXd() : it->second.U;
}

LearnerCore::PlantState* LearnerCore::stateFor(std::uint32_t plant, std::int32_t trial,
                                               Outcome& out) {
  const auto it = plants_.find(plant);
  if (it == plants_.end()) {
    out.disposition = Disposition::kOtherPlant;
    out.field = "plant_id";
    out.value = std::to_string(plant);
    out.why = "not served";
    return nullptr;
  }
  PlantState& s = it->second;
  if (trial != s.iteration) {
    out.disposition = Disposition::kIgnored;
    out.field = "trial";
    out.value = std::to_string(trial);
    out.why = std::string(trial < s.iteration ? "stale" : "future") +
              ": the current iteration is " + std::to_string(s.iteration);
    return nullptr;
  }
  return &s;
}

Outcome LearnerCore::onPlantTrial(const ilc::PlantTrial& trial,
                                  std::chrono::steady_clock::time_point received) {
  Outcome out;
  PlantState* s = stateFor(trial.plant_id(), trial.trial(), out);
  if (s == nullptr) return out;
  if (auto refused = checkPlantTrial(trial, static_cast<std::size_t>(N_))) {
    s->plant_trial.reset();
    s->estimate_trial.reset();
    return *refused;
  }
  s->plant_trial = trial;  // a repeated trial's record replaces the one held
  if (!s->estimate_trial) return out;  // kHeld
  return tryUpdate(trial.plant_id(), *s, received);
}

Outcome LearnerCore::onEstimateTrial(const ilc::EstimateTrial& estimate,
                                     std::chrono::steady_clock::time_point received) {
  Outcome out;
  PlantState* s = stateFor(estimate.plant_id(), estimate.trial(), out);
  if (s == nullptr) return out;
  if (auto refused =
          checkVector(estimate.theta_a_hat(), "theta_a_hat", static_cast<std::size_t>(N_) + 1,
                      "N + 1")) {
    refused->missing.assign(estimate.missing().begin(), estimate.missing().end());
    s->plant_trial.reset();
    s->estimate_trial.reset();
    return *refused;
  }
  s->estimate_trial = estimate;
  if (!s->plant_trial) {
    out.missing.assign(estimate.missing().begin(), estimate.missing().end());
    return out;  // kHeld
  }
  return tryUpdate(estimate.plant_id(), *s, received);
}

Outcome LearnerCore::tryUpdate(std::uint32_t plant, PlantState& s,
                               std::chrono::steady_clock::time_point received) {
  // The pair is used up whatever happens next: a refusal means trial k is run again.
  const ilc::EstimateTrial estimate = std::move(*s.estimate_trial);
  s.plant_trial.reset();
  s.estimate_trial.reset();
  const std::vector<double>& hat = estimate.theta_a_hat();
  std::vector<std::uint32_t> missing(estimate.missing().begin(), estimate.missing().end());

  // E_k(t) = r(t) - theta_a_hat(t), t = 1 .. N  (hat has N + 1 entries, checked on arrival).
  const Eigen::Map<const Eigen::VectorXd> hat_out(hat.data() + 1, N_);
  const Eigen::VectorXd E = ref_out_ - hat_out;
  const Eigen::VectorXd next = ilc_->update(s.U, E);

  auto refuse = [&missing](std::string field, std::string value, std::string why) {
    Outcome r = refusal(std::move(field), std::move(value), std::move(why));
    r.missing = missing;
    return r;
  };
  if (next.size() != N_) {
    return refuse("u_next.size", std::to_string(next.size()),
                  "the ILC update returned no input of length N = " + std::to_string(N_));
  }
  for (Eigen::Index i = 0; i < next.size(); ++i) {
    if (!std::isfinite(next(i))) {
      return refuse("u_next[" + std::to_string(i) + "]", printed(next(i)), "not finite");
    }
    if (std::abs(next(i)) > u_max_) {
      return refuse("u_next[" + std::to_string(i) + "]", printed(next(i)),
                    "|u| exceeds controller.u_max = " + printed(u_max_));
    }
  }

  s.U = next;
  ++s.iteration;
  ilc::IlcInput msg;
  msg.plant_id(plant);
  msg.iteration(s.iteration);
  msg.sample_time(T_);
  msg.u(std::vector<double>(next.data(), next.data() + next.size()));
  Outcome out;
  out.missing = std::move(missing);
  out.disposition = Disposition::kUpdated;
  out.input = std::move(msg);
  out.update_time = std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::steady_clock::now() - received);
  return out;
}

}  // namespace flexarm::learner
