#include "learner/learner_core.hpp"

#include <algorithm>
#include <cmath>
#include <set>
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

// A malformed record: dropped, and what the learner holds stays as it was.
Outcome malformed(std::string field, std::string value, std::string why) {
  Outcome out = refusal(std::move(field), std::move(value), std::move(why));
  out.disposition = Disposition::kRejected;
  return out;
}

// Rejects a vector of the wrong length or with a non-finite entry; nullopt when it is fine.
std::optional<Outcome> checkVector(const std::vector<double>& v, const char* name,
                                   std::size_t expected, const char* expected_text) {
  if (v.size() != expected) {
    return malformed(std::string(name) + ".size", std::to_string(v.size()),
                     std::string("expected ") + expected_text + " = " + std::to_string(expected));
  }
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) {
      return malformed(std::string(name) + "[" + std::to_string(i) + "]", printed(v[i]),
                       "not finite");
    }
  }
  return std::nullopt;
}

// EstimateTrial.missing: at most N + 1 indices, each <= N, strictly increasing.
std::optional<Outcome> checkMissing(const std::vector<std::uint32_t>& missing, std::size_t N) {
  if (missing.size() > N + 1) {
    return malformed("missing.size", std::to_string(missing.size()),
                     "more than N + 1 = " + std::to_string(N + 1) + " indices");
  }
  for (std::size_t i = 0; i < missing.size(); ++i) {
    if (missing[i] > N) {
      return malformed("missing[" + std::to_string(i) + "]", std::to_string(missing[i]),
                       "beyond the trial's last sample N = " + std::to_string(N));
    }
    if (i > 0 && missing[i] <= missing[i - 1]) {
      return malformed("missing[" + std::to_string(i) + "]", std::to_string(missing[i]),
                       "not above the previous index " + std::to_string(missing[i - 1]));
    }
  }
  return std::nullopt;
}

std::optional<Outcome> checkPlantTrial(const ilc::PlantTrial& t, std::size_t N) {
  if (t.outcome() != ilc::TRIAL_COMPLETED && t.outcome() != ilc::TRIAL_ABORTED) {
    return malformed("outcome", std::to_string(static_cast<std::uint32_t>(t.outcome())),
                     "unknown outcome");
  }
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
    case Disposition::kNotLearning: return "not a learning trial";
    case Disposition::kRefused: return "refused";
    case Disposition::kRejected: return "rejected";
  }
  return "?";
}

std::vector<std::uint32_t> parsePlantIds(const std::string& text) {
  auto bad = [&text](const std::string& item, const std::string& why) {
    return std::invalid_argument("--plant-ids '" + text + "': item '" + item + "' " + why);
  };
  auto number = [&bad](const std::string& item, const std::string& digits) {
    if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos)
      throw bad(item, "is not a plant id or a range such as 0-31");
    if (digits.size() > 10 || std::stoull(digits) > 0xffffffffull)
      throw bad(item, "is beyond the largest plant id 4294967295");
    return static_cast<std::uint32_t>(std::stoull(digits));
  };
  std::set<std::uint32_t> ids;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string item = text.substr(start, comma - start);
    const std::size_t dash = item.find('-');
    if (dash == std::string::npos) {
      ids.insert(number(item, item));
    } else {
      const std::uint32_t lo = number(item, item.substr(0, dash));
      const std::uint32_t hi = number(item, item.substr(dash + 1));
      if (hi < lo) throw bad(item, "ends below its start");
      if (hi - lo >= 65536) throw bad(item, "spans more than 65536 plants");
      for (std::uint64_t p = lo; p <= hi; ++p) ids.insert(static_cast<std::uint32_t>(p));
    }
    start = comma + 1;
  }
  return std::vector<std::uint32_t>(ids.begin(), ids.end());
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
  updater_ = d.updater;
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

ilc::IlcInput LearnerCore::resume(std::uint32_t plant, std::int32_t iteration,
                                  const Eigen::VectorXd& U) {
  if (iteration < 0)
    throw std::invalid_argument("learner resume: iteration = " + std::to_string(iteration) +
                                ": must be >= 0");
  if (U.size() != N_)
    throw std::invalid_argument("learner resume: U has " + std::to_string(U.size()) +
                                " values, expected N = " + std::to_string(N_));
  for (Eigen::Index t = 0; t < U.size(); ++t) {
    if (!std::isfinite(U(t)) || std::abs(U(t)) > u_max_)
      throw std::invalid_argument("learner resume: u[" + std::to_string(t) + "] = " +
                                  std::to_string(U(t)) + ": not finite or beyond u_max = " +
                                  std::to_string(u_max_));
  }
  PlantState& s = plants_[plant];
  s = PlantState{};
  s.iteration = iteration;
  s.U = U;
  ilc::IlcInput msg;
  msg.plant_id(plant);
  msg.iteration(iteration);
  msg.sample_time(T_);
  msg.u(std::vector<double>(U.data(), U.data() + U.size()));
  return msg;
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
  if (trial < 0) {
    out.disposition = Disposition::kNotLearning;
    out.field = "trial";
    out.value = std::to_string(trial);
    out.why = "not a learning trial (identification)";
    return nullptr;
  }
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
    if (refused->disposition == Disposition::kRefused) {
      s->plant_trial.reset();
      s->estimate_trial.reset();
    }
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
  if (auto rejected =
          checkVector(estimate.theta_a_hat(), "theta_a_hat", static_cast<std::size_t>(N_) + 1,
                      "N + 1")) {
    rejected->missing.assign(estimate.missing().begin(), estimate.missing().end());
    return *rejected;
  }
  const std::vector<std::uint32_t> missing(estimate.missing().begin(), estimate.missing().end());
  if (auto rejected = checkMissing(missing, static_cast<std::size_t>(N_))) return *rejected;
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
  const std::uint64_t trial_end_ns = s.plant_trial->end_ns();
  s.plant_trial.reset();
  s.estimate_trial.reset();
  const std::vector<double>& hat = estimate.theta_a_hat();
  std::vector<std::uint32_t> missing(estimate.missing().begin(), estimate.missing().end());

  // E_k(t) = r(t) - theta_a_hat(t), t = 1 .. N  (hat has N + 1 entries, checked on arrival).
  const Eigen::Map<const Eigen::VectorXd> hat_out(hat.data() + 1, N_);
  const Eigen::VectorXd E = ref_out_ - hat_out;
  const Eigen::VectorXd next = updater_->update(s.U, E);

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
  out.trial_end_ns = trial_end_ns;
  out.update_time = std::chrono::duration_cast<std::chrono::nanoseconds>(
      std::chrono::steady_clock::now() - received);
  return out;
}

}  // namespace flexarm::learner
