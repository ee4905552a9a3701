#include "recorder/attempt_book.hpp"

#include <cmath>
#include <limits>
#include <set>
#include <utility>

#include "config/experiment_config.hpp"
#include "ilc/trial_metrics.hpp"

namespace flexarm::recorder {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool sameValue(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

// The error measures of one series against r(0..N); NaN when y is not N + 1 finite values.
TrialErrors seriesErrors(const Eigen::VectorXd& reference, const std::vector<double>& y) {
  const Eigen::Map<const Eigen::VectorXd> v(y.data(), static_cast<Eigen::Index>(y.size()));
  return trialErrors(reference, v);
}

}  // namespace

AttemptBook::AttemptBook(std::uint32_t plant, Eigen::VectorXd reference, SeriesSource source)
    : plant_(plant), reference_(std::move(reference)), source_(std::move(source)) {}

AttemptBook::Changes AttemptBook::resume(const Stored& stored) {
  Changes c;
  std::set<std::int32_t> trials;
  for (const recorder_db::AttemptRow& row : stored.attempts) {
    Attempt& a = attempts_[{row.trial, row.attempt}];
    a.written_status = row.status;
    a.written_reason = row.reason;
    trials.insert(row.trial);
  }
  for (const recorder_db::PlantTrialRow& row : stored.plant_trials) {
    Attempt& a = attempts_[{row.trial, row.attempt}];
    a.plant = true;
    a.completed = row.outcome == "completed";
    a.reason = row.reason;
    a.start_ns = row.start_ns;
    a.end_ns = row.end_ns;
    trials.insert(row.trial);
  }
  for (const recorder_db::EstimateTrialRow& row : stored.estimate_trials) {
    attempts_[{row.trial, row.attempt}].estimate = true;
    trials.insert(row.trial);
  }
  for (const recorder_db::CommandTrialRow& row : stored.command_trials) {
    attempts_[{row.trial, row.attempt}].command = true;
    trials.insert(row.trial);
  }
  for (const recorder_db::TrialRow& row : stored.trial_rows) rows_[row.iteration] = row;
  for (const std::int32_t trial : trials) evaluate(trial, c);
  return c;
}

AttemptBook::Changes AttemptBook::seen(const protocol::AttemptId& id) {
  Changes c;
  attempts_[id];
  evaluate(id.trial, c);
  return c;
}

AttemptBook::Changes AttemptBook::plantRecord(const protocol::AttemptId& id, bool completed,
                                              const std::string& reason, std::uint64_t start_ns,
                                              std::uint64_t end_ns,
                                              std::vector<double> theta_a_encoder) {
  Changes c;
  Attempt& a = attempts_[id];
  if (a.plant) {
    // The record again (a replay): its series serves a trial row still to be written.
    if (a.completed && id.trial >= 0 && !a.estimate && !a.encoder)
      a.encoder = std::move(theta_a_encoder);
    return c;
  }
  a.plant = true;
  a.completed = completed;
  a.reason = reason;
  a.start_ns = start_ns;
  a.end_ns = end_ns;
  if (completed && id.trial >= 0) a.encoder = std::move(theta_a_encoder);
  evaluate(id.trial, c);
  return c;
}

AttemptBook::Changes AttemptBook::estimateRecord(const protocol::AttemptId& id,
                                                 std::vector<double> theta_a_hat) {
  Changes c;
  Attempt& a = attempts_[id];
  if (a.estimate) {
    if (id.trial >= 0 && !a.plant && !a.estimate_series) a.estimate_series = std::move(theta_a_hat);
    return c;
  }
  a.estimate = true;
  // Kept for the trial row until the PlantTrial comes (none for an aborted attempt).
  if (id.trial >= 0 && !(a.plant && !a.completed)) a.estimate_series = std::move(theta_a_hat);
  evaluate(id.trial, c);
  return c;
}

AttemptBook::Changes AttemptBook::commandRecord(const protocol::AttemptId& id) {
  Changes c;
  attempts_[id].command = true;
  evaluate(id.trial, c);
  return c;
}

void AttemptBook::evaluate(std::int32_t trial, Changes& c) {
  // The attempts of `trial`: [first, end).
  const auto first = attempts_.lower_bound({trial, 0});
  auto end = first;
  while (end != attempts_.end() && end->first.trial == trial) ++end;
  std::optional<std::uint32_t> used;
  for (auto it = first; it != end; ++it) {
    const Attempt& a = it->second;
    if (a.plant && a.completed && (trial == kIdentificationTrial || a.estimate))
      used = it->first.attempt;
  }
  for (auto it = first; it != end; ++it) {
    Attempt& a = it->second;
    const std::string status = !a.plant          ? "incomplete"
                               : !a.completed    ? "aborted"
                               : it->first.attempt == used ? "used"
                                                           : "completed";
    const std::string reason = a.plant ? a.reason : "";
    if (status == a.written_status && reason == a.written_reason) continue;
    const std::string before = a.written_status;
    a.written_status = status;
    a.written_reason = reason;
    c.attempts.push_back({plant_, trial, it->first.attempt, status, reason});
    if (status == "aborted" || (before == "used" && status == "completed")) {
      c.notes.push_back(protocol::toString(it->first) + " is " +
                        (status == "aborted" ? "aborted" : "replaced by a later attempt") +
                        (reason.empty() ? std::string() : " (" + reason + ")") +
                        ": its rows stay, marked '" + status + "' in the attempt table");
    }
  }
  if (trial >= 0 && used) {
    const auto row = rows_.find(trial);
    if (row == rows_.end() || row->second.attempt != *used) {
      const recorder_db::TrialRow fresh = trialRow({trial, *used}, attempts_[{trial, *used}]);
      if (row != rows_.end()) {
        c.notes.push_back("trial " + std::to_string(trial) + ": its row now comes from attempt " +
                          std::to_string(*used) + " (was attempt " +
                          std::to_string(row->second.attempt) + ")");
      }
      rows_[trial] = fresh;
      c.trial_rows.push_back(fresh);
      if (trial == 0) refreshRatios(c);
    }
  }
  // An attempt with both records, or aborted, never gives a trial row again (the used one
  // has given its own): its series are not needed.
  for (auto it = first; it != end; ++it) {
    Attempt& a = it->second;
    if (a.plant && (a.estimate || !a.completed)) {
      a.encoder.reset();
      a.estimate_series.reset();
    }
  }
}

recorder_db::TrialRow AttemptBook::trialRow(const protocol::AttemptId& id, Attempt& a) {
  const int N = static_cast<int>(reference_.size()) - 1;
  const TrialErrors enc = seriesErrors(reference_, series(id, a.encoder, Series::kEncoder));
  const TrialErrors est =
      seriesErrors(reference_, series(id, a.estimate_series, Series::kEstimate));
  recorder_db::TrialRow row;
  row.plant_id = plant_;
  row.iteration = id.trial;
  row.attempt = id.attempt;
  row.start_ns = a.start_ns;
  row.end_ns = a.end_ns;
  row.samples = static_cast<std::uint32_t>(N);
  row.max_error_encoder = enc.max_abs;
  row.max_error_estimate = est.max_abs;
  row.rms_error_encoder = enc.rms;
  row.rms_error_estimate = est.rms;
  row.ratio = id.trial == 0 ? (enc.max_abs > 0.0 && std::isfinite(enc.max_abs) ? 1.0 : kNaN)
                            : ratioOf(enc.max_abs);
  return row;
}

std::vector<double> AttemptBook::series(const protocol::AttemptId& id,
                                        std::optional<std::vector<double>>& kept, Series which) {
  if (kept) return *kept;
  return source_ ? source_(id, which) : std::vector<double>{};
}

double AttemptBook::ratioOf(double max_error_encoder) const {
  const auto trial0 = rows_.find(0);
  const double base = trial0 == rows_.end() ? kNaN : trial0->second.max_error_encoder;
  if (!std::isfinite(base) || base <= 0.0) return kNaN;
  return max_error_encoder / base;
}

void AttemptBook::refreshRatios(Changes& c) {
  for (auto& [trial, row] : rows_) {
    const double ratio = ratioOf(row.max_error_encoder);
    if (sameValue(ratio, row.ratio)) continue;
    row.ratio = ratio;
    bool listed = false;
    for (recorder_db::TrialRow& r : c.trial_rows) {
      if (r.iteration == trial) {
        r = row;
        listed = true;
      }
    }
    if (!listed) c.trial_rows.push_back(row);
  }
}

bool AttemptBook::hasPlantRecord(const protocol::AttemptId& id) const noexcept {
  const auto it = attempts_.find(id);
  return it != attempts_.end() && it->second.plant;
}

bool AttemptBook::hasEstimateRecord(const protocol::AttemptId& id) const noexcept {
  const auto it = attempts_.find(id);
  return it != attempts_.end() && it->second.estimate;
}

bool AttemptBook::hasCommandRecord(const protocol::AttemptId& id) const noexcept {
  const auto it = attempts_.find(id);
  return it != attempts_.end() && it->second.command;
}

std::optional<std::uint32_t> AttemptBook::used(std::int32_t trial) const noexcept {
  std::optional<std::uint32_t> out;
  for (auto it = attempts_.lower_bound({trial, 0}); it != attempts_.end() && it->first.trial == trial;
       ++it) {
    if (it->second.written_status == "used") out = it->first.attempt;
  }
  return out;
}

std::string AttemptBook::status(const protocol::AttemptId& id) const {
  const auto it = attempts_.find(id);
  return it == attempts_.end() ? std::string() : it->second.written_status;
}

std::vector<protocol::AttemptId> AttemptBook::attempts() const {
  std::vector<protocol::AttemptId> out;
  out.reserve(attempts_.size());
  for (const auto& [id, a] : attempts_) {
    (void)a;
    out.push_back(id);
  }
  return out;
}

}  // namespace flexarm::recorder
