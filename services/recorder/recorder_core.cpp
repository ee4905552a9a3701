#include "recorder/recorder_core.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

#include "flexarm_idl/names.hpp"
#include "ilc/trial_metrics.hpp"
#include "reference/s_curve.hpp"

namespace flexarm::recorder {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();


// max_error_encoder / trial 0's; NaN while trial 0's is unknown or not a positive number.
double ratioTo(double max_error, double trial0) {
  if (!std::isfinite(trial0) || trial0 <= 0.0) return kNaN;
  return max_error / trial0;
}

bool sameValue(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

bool known(const char* enum_name) { return std::string(enum_name) != "unknown"; }

std::string printed(double v) {
  std::ostringstream out;
  out.precision(17);
  out << v;
  return out.str();
}

constexpr double kSampleTimeTolerance = 1e-12;  // [s], IlcInput.sample_time vs the config's

std::string joined(const std::vector<std::uint32_t>& v) {
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i > 0) out += ",";
    out += std::to_string(v[i]);
  }
  return out;
}

// The error measures of one series against r(0..N); NaN when y is not N + 1 finite values.
TrialErrors seriesErrors(const Eigen::VectorXd& reference, const std::vector<double>& y) {
  const Eigen::Map<const Eigen::VectorXd> v(y.data(), static_cast<Eigen::Index>(y.size()));
  return trialErrors(reference, v);
}

}  // namespace

RecorderCore::RecorderCore(recorder_db::RunDatabase& db, const ExperimentConfig& cfg,
                           std::set<std::uint32_t> plants)
    : db_(db),
      N_(cfg.trialSamples()),
      n_id_([&cfg] {
        try {
          return cfg.identificationSamples();
        } catch (const std::invalid_argument&) {
          return 0;
        }
      }()),
      T_(cfg.sample_time),
      u_max_(cfg.controller.u_max),
      reference_(sampleSCurve(cfg.reference, cfg.sample_time).angle) {
  for (std::uint32_t p : plants) plants_[p];
  resumeFromDatabase();
}

void RecorderCore::resumeFromDatabase() {
  for (auto& [plant, s] : plants_) {
    for (const recorder_db::TrialRow& row : db_.trial_rows(plant)) {
      s.rows[row.iteration] = row;
      s.with_data.insert(row.iteration);
      s.current = std::max(s.current, row.iteration);
      ++counts_.resumed_rows;
    }
    // The trial that was under way when a previous recorder stopped: its rows are kept (the
    // plant's record back-fills the rest), and a START of it that follows is a repeat only
    // when it is the second one this recorder sees (s.started is not restored).
    const std::int32_t next = s.current + 1;
    for (const std::int32_t k : {kIdentificationTrial, next}) {
      if (db_.count("sensor", plant, k) > 0 || db_.count("command", plant, k) > 0) {
        s.with_data.insert(k);
        if (k >= 0) s.current = std::max(s.current, k);
      }
    }
  }
}

std::vector<std::int32_t> RecorderCore::missingTrials(std::uint32_t plant,
                                                      std::int32_t last) const {
  std::vector<std::int32_t> out;
  const auto it = plants_.find(plant);
  for (std::int32_t k = 0; k <= last; ++k) {
    if (it == plants_.end() || it->second.rows.count(k) == 0) out.push_back(k);
  }
  return out;
}

void RecorderCore::writeMeta(const RunMeta& meta) {
  db_.set_meta("config_path", meta.config_path);
  db_.set_meta("config", meta.config_text);
  db_.set_meta("seed", std::to_string(meta.seed));
  db_.set_meta("started_at", meta.started_at);
  db_.set_meta("domain", std::to_string(meta.domain));
  db_.set_meta("samples", std::to_string(N_));
  db_.set_meta("identification_samples", std::to_string(n_id_));
  std::ostringstream T;
  T.precision(17);
  T << T_;
  db_.set_meta("sample_time", T.str());
  std::string ids;
  for (const auto& [plant, state] : plants_) {
    (void)state;
    ids += (ids.empty() ? "" : ",") + std::to_string(plant);
  }
  db_.set_meta("plant_ids", ids);
}

Received RecorderCore::reject(std::string field, std::string value, std::string why) {
  ++counts_.rejected;
  Received r;
  r.verdict = Verdict::kRejected;
  r.field = std::move(field);
  r.value = std::move(value);
  r.why = std::move(why);
  return r;
}

RecorderCore::PlantState* RecorderCore::accept(std::uint32_t plant, std::int32_t trial,
                                               Received& r) {
  const auto it = plants_.find(plant);
  if (it == plants_.end()) {
    ++counts_.other_plant;
    r.verdict = Verdict::kOtherPlant;
    r.field = "plant_id";
    r.value = std::to_string(plant);
    r.why = "not served";
    return nullptr;
  }
  if (trial < 0 && !(trial == kIdentificationTrial && n_id_ > 0)) {
    r = reject("trial", std::to_string(trial), "must be >= 0");
    return nullptr;
  }
  if (!futureTrialOk(it->second, trial, r)) return nullptr;
  return &it->second;
}

int RecorderCore::samplesOf(std::int32_t trial) const noexcept {
  return trial == kIdentificationTrial && n_id_ > 0 ? n_id_ : N_;
}

bool RecorderCore::futureTrialOk(const PlantState& s, std::int32_t trial, Received& r) {
  if (s.current >= 0 && trial > s.current + 1) {
    r = reject("trial", std::to_string(trial),
               "no such trial: trial " + std::to_string(s.current) + " is the latest started");
    return false;
  }
  return true;
}

bool RecorderCore::liveSample(PlantState& s, int topic, std::int32_t trial, std::uint32_t index,
                              std::uint64_t stamp,
                              std::initializer_list<std::pair<const char*, double>> values,
                              Received& r) {
  if (index > static_cast<std::uint32_t>(samplesOf(trial))) {
    r = reject("index", std::to_string(index),
               "outside 0 .. N = " + std::to_string(samplesOf(trial)));
    return false;
  }
  for (const auto& [name, value] : values) {
    if (!std::isfinite(value)) {
      r = reject(name, printed(value), "not finite");
      return false;
    }
  }
  const auto key = std::make_pair(topic, trial);
  PlantState::Live& live = s.live[key];
  std::array<double, 3> given{};
  std::size_t n = 0;
  for (const auto& value : values)
    if (n < given.size()) given[n++] = value.second;
  if (stamp != 0 && static_cast<std::int64_t>(index) == live.highest && stamp == live.stamp &&
      given == live.values) {
    ++counts_.repeats_live;
    r.verdict = Verdict::kRepeat;
    return false;
  }
  if (static_cast<std::int64_t>(index) <= live.highest) {
    r = reject("index", std::to_string(index),
               "duplicate or out of order: index " + std::to_string(live.highest) +
                   " was received already");
    return false;
  }
  live.highest = index;
  live.stamp = stamp;
  live.values = given;
  ++live.count;
  return true;
}

bool RecorderCore::finiteSeries(const std::vector<double>& v, const char* name, Received& r) {
  for (std::size_t t = 0; t < v.size(); ++t) {
    if (!std::isfinite(v[t])) {
      r = reject(std::string(name) + "[" + std::to_string(t) + "]", printed(v[t]), "not finite");
      return false;
    }
  }
  return true;
}

bool RecorderCore::rowNotWritten(const PlantState& s, std::int32_t trial, Received& r) {
  if (s.rows.count(trial) != 0) {
    r = reject("trial", std::to_string(trial),
               "its trial row is written already (a repeat begins with TRIAL_START)");
    return false;
  }
  return true;
}

Received RecorderCore::stored(PlantState& s, std::int32_t trial) {
  ++counts_.stored;
  s.with_data.insert(trial);
  return Received{};
}

Received RecorderCore::onSensor(const ilc::SensorSample& m) {
  Received r;
  PlantState* s = accept(m.plant_id(), m.trial(), r);
  if (s == nullptr) return r;
  if (!liveSample(*s, 0, m.trial(), m.index(), m.stamp_ns(),
                  {{"theta_m", m.theta_m()}, {"arm_acc", m.arm_acc()},
                   {"theta_a_encoder", m.theta_a_encoder()}},
                  r)) {
    return r;
  }
  db_.insert(recorder_db::SensorRow{m.plant_id(), m.trial(), m.index(), m.stamp_ns(),
                                    m.theta_m(), m.arm_acc(), m.theta_a_encoder()});
  return stored(*s, m.trial());
}

Received RecorderCore::onCommand(const ilc::ActuatorCommand& m) {
  Received r;
  PlantState* s = accept(m.plant_id(), m.trial(), r);
  if (s == nullptr) return r;
  // The controller's stale-timeout 0 V answers no sample; the plant does not apply it, and
  // stored it would take the place of the real command for that index.
  if (m.sensor_stamp_ns() == 0)
    return reject("sensor_stamp_ns", "0", "answers no sample (the controller's stale-timeout command)");
  if (!liveSample(*s, 1, m.trial(), m.index(), m.sensor_stamp_ns(),
                  {{"u", m.u()}, {"u_fb", m.u_fb()}, {"u_ilc", m.u_ilc()}}, r)) {
    return r;
  }
  db_.insert(recorder_db::CommandRow{m.plant_id(), m.trial(), m.index(), m.sensor_stamp_ns(),
                                     m.u_fb(), m.u_ilc(), m.u()});
  return stored(*s, m.trial());
}

Received RecorderCore::onArmEstimate(const ilc::ArmAngleEstimate& m) {
  Received r;
  PlantState* s = accept(m.plant_id(), m.trial(), r);
  if (s == nullptr) return r;
  if (!liveSample(*s, 2, m.trial(), m.index(), 0, {{"theta_a_hat", m.theta_a_hat()}}, r)) {
    return r;
  }
  db_.insert(recorder_db::EstimateRow{m.plant_id(), m.trial(), m.index(), m.theta_a_hat()});
  return stored(*s, m.trial());
}

Received RecorderCore::onIlcInput(const ilc::IlcInput& m) {
  Received r;
  // Held while its iteration is beyond the next trial, as the trial records are.
  if (deferIfAhead(m.plant_id(), m.iteration(), Deferred{{}, {}, m, {}}, r)) return r;
  PlantState* s = accept(m.plant_id(), m.iteration(), r);
  if (s == nullptr || m.iteration() < 0) {
    if (s != nullptr) r = reject("iteration", std::to_string(m.iteration()), "must be >= 0");
    if (r.field == "trial") r.field = "iteration";
    return r;
  }
  if (!(std::abs(m.sample_time() - T_) <= kSampleTimeTolerance)) {
    return reject("sample_time", printed(m.sample_time()),
                  "differs from the configured sample time " + printed(T_));
  }
  if (m.u().size() != static_cast<std::size_t>(N_)) {
    return reject("u.size", std::to_string(m.u().size()), "expected N = " + std::to_string(N_));
  }
  if (!finiteSeries(m.u(), "u", r)) return r;
  for (std::size_t t = 0; t < m.u().size(); ++t) {
    if (std::abs(m.u()[t]) > u_max_) {
      return reject("u[" + std::to_string(t) + "]", printed(m.u()[t]),
                    "exceeds controller.u_max = " + printed(u_max_));
    }
  }
  for (std::size_t t = 0; t < m.u().size(); ++t) {
    db_.insert(recorder_db::IlcInputRow{m.plant_id(), m.iteration(),
                                        static_cast<std::uint32_t>(t), m.u()[t]});
  }
  ++counts_.stored;  // an input belongs to no attempt of a trial: not trial data
  s->highest_input = std::max(s->highest_input, m.iteration());
  return Received{};
}

bool RecorderCore::deferIfAhead(std::uint32_t plant, std::int32_t trial, Deferred record,
                                Received& r) {
  const auto it = plants_.find(plant);
  if (it == plants_.end()) return false;
  PlantState& s = it->second;
  if (s.current < 0 || trial <= s.current + 1 || trial > s.current + 1 + kMaxDeferredTrials ||
      s.deferred.size() >= 3 * static_cast<std::size_t>(kMaxDeferredTrials))
    return false;
  s.deferred.emplace(trial, std::move(record));
  ++counts_.deferred;
  r.note = "trial " + std::to_string(trial) + " record held until the trial is reached (trial " +
           std::to_string(s.current) + " is the latest started here)";
  return true;
}

void RecorderCore::merge(const Received& got, Received& r) {
  r.trial_rows.insert(r.trial_rows.end(), got.trial_rows.begin(), got.trial_rows.end());
  if (got.verdict == Verdict::kRejected && r.verdict != Verdict::kRejected) {
    r.verdict = got.verdict;
    r.field = got.field;
    r.value = got.value;
    r.why = got.why;
  }
}

void RecorderCore::releaseDeferred(std::uint32_t plant, Received& r) {
  const auto it = plants_.find(plant);
  if (it == plants_.end()) return;
  PlantState& s = it->second;
  while (!s.deferred.empty() && s.deferred.begin()->first <= s.current + 1) {
    Deferred d = std::move(s.deferred.begin()->second);
    s.deferred.erase(s.deferred.begin());
    const Received got = d.plant_trial      ? onPlantTrial(*d.plant_trial)
                         : d.estimate_trial ? onEstimateTrial(*d.estimate_trial)
                         : d.input          ? onIlcInput(*d.input)
                                            : onCommandTrial(*d.command_trial);
    merge(got, r);
  }
}

Received RecorderCore::onPlantTrial(const ilc::PlantTrial& m) {
  Received r;
  if (deferIfAhead(m.plant_id(), m.trial(), Deferred{m, {}, {}, {}}, r)) return r;
  PlantState* s = accept(m.plant_id(), m.trial(), r);
  if (s == nullptr) return r;
  if (!known(ilc::name(m.outcome()))) {
    return reject("outcome", std::to_string(static_cast<std::uint32_t>(m.outcome())),
                  "unknown outcome");
  }
  // A completed trial has every sample; an aborted one has those it got to.
  const bool completed = m.outcome() == ilc::TRIAL_COMPLETED;
  const int n = samplesOf(m.trial());
  const std::size_t max_samples = static_cast<std::size_t>(n) + 1;
  const std::pair<const char*, const std::vector<double>*> series[] = {
      {"theta_m", &m.theta_m()}, {"arm_acc", &m.arm_acc()},
      {"theta_a_encoder", &m.theta_a_encoder()}};
  for (const auto& [name, v] : series) {
    if (v->size() > max_samples) {
      return reject(std::string(name) + ".size", std::to_string(v->size()),
                    "more than N + 1 = " + std::to_string(max_samples) + " samples");
    }
    if (completed && v->size() != max_samples) {
      return reject(std::string(name) + ".size", std::to_string(v->size()),
                    "a completed trial has N + 1 = " + std::to_string(max_samples) + " samples");
    }
    if (!finiteSeries(*v, name, r)) return r;
  }
  if (m.u().size() > static_cast<std::size_t>(n)) {
    return reject("u.size", std::to_string(m.u().size()),
                  "more than N = " + std::to_string(n) + " values");
  }
  if (completed && m.u().size() != static_cast<std::size_t>(n)) {
    return reject("u.size", std::to_string(m.u().size()),
                  "a completed trial has N = " + std::to_string(n) + " values");
  }
  if (!finiteSeries(m.u(), "u", r)) return r;
  if (!rowNotWritten(*s, m.trial(), r)) return r;

  db_.insert(recorder_db::PlantTrialRow{
      m.plant_id(), m.trial(), ilc::name(m.outcome()),
      m.start_ns(), m.end_ns(), m.missed_commands(), m.reason().to_string(),
      static_cast<std::uint32_t>(m.theta_m().size())});
  // Back-fill: a sensor row per index all three series reach; INSERT OR IGNORE keeps the live
  // rows, and stamp_ns 0 marks the rows that came from here.
  const std::size_t filled =
      std::min({m.theta_m().size(), m.arm_acc().size(), m.theta_a_encoder().size()});
  for (std::size_t t = 0; t < filled; ++t) {
    db_.insert(recorder_db::SensorRow{m.plant_id(), m.trial(), static_cast<std::uint32_t>(t), 0,
                                      m.theta_m()[t], m.arm_acc()[t], m.theta_a_encoder()[t]});
  }
  counts_.backfilled += filled;
  for (std::size_t t = 0; t < m.u().size(); ++t) {
    db_.insert(recorder_db::AppliedInputRow{m.plant_id(), m.trial(),
                                            static_cast<std::uint32_t>(t), m.u()[t]});
  }

  r = stored(*s, m.trial());
  const std::pair<std::uint64_t, std::uint64_t> span{m.start_ns(), m.end_ns()};
  s->spans[m.trial()] = span;
  if (const auto w = s->commands_waiting.find(m.trial()); w != s->commands_waiting.end()) {
    // Newest first: the last record of a trial is its last attempt's. Once one is stored, the
    // others are records of other attempts (duplicates now); a later attempt's stay held.
    std::vector<ilc::CommandTrial> held = std::move(w->second);
    s->commands_waiting.erase(w);
    for (auto it = held.rbegin(); it != held.rend(); ++it) {
      merge(s->commands_filled.count(m.trial()) != 0
                ? reject("trial", std::to_string(m.trial()),
                         "command_trial: a record of this attempt is stored already")
                : fillCommands(*s, *it, span),
            r);
    }
  }
  if (m.trial() < 0) return r;  // the identification trial has no trial row
  s->pending[m.trial()].plant_trial = m;
  tryTrialRow(m.plant_id(), *s, m.trial(), r);
  return r;
}

Received RecorderCore::onEstimateTrial(const ilc::EstimateTrial& m) {
  Received r;
  if (deferIfAhead(m.plant_id(), m.trial(), Deferred{{}, m, {}, {}}, r)) return r;
  PlantState* s = accept(m.plant_id(), m.trial(), r);
  if (s == nullptr) return r;
  const std::size_t max_samples = static_cast<std::size_t>(N_) + 1;
  if (m.theta_a_hat().size() != max_samples) {
    return reject("theta_a_hat.size", std::to_string(m.theta_a_hat().size()),
                  "expected N + 1 = " + std::to_string(max_samples) + " samples");
  }
  if (!finiteSeries(m.theta_a_hat(), "theta_a_hat", r)) return r;
  const std::vector<std::uint32_t> missing(m.missing().begin(), m.missing().end());
  if (missing.size() > max_samples) {
    return reject("missing.size", std::to_string(missing.size()),
                  "more than N + 1 = " + std::to_string(max_samples) + " indices");
  }
  for (std::size_t i = 0; i < missing.size(); ++i) {
    if (missing[i] > static_cast<std::uint32_t>(N_) || (i > 0 && missing[i] <= missing[i - 1])) {
      return reject("missing[" + std::to_string(i) + "]", std::to_string(missing[i]),
                    "indices are 0 .. N = " + std::to_string(N_) + ", increasing");
    }
  }
  if (!rowNotWritten(*s, m.trial(), r)) return r;
  db_.insert(recorder_db::EstimateTrialRow{m.plant_id(), m.trial(), m.estimator().to_string(),
                                           static_cast<std::uint32_t>(m.theta_a_hat().size()),
                                           static_cast<std::uint32_t>(missing.size()),
                                           joined(missing)});
  for (std::size_t t = 0; t < m.theta_a_hat().size(); ++t) {
    db_.insert(recorder_db::TrialEstimateRow{m.plant_id(), m.trial(),
                                             static_cast<std::uint32_t>(t), m.theta_a_hat()[t]});
    // Back-fill of the live estimates: INSERT OR IGNORE keeps every row that arrived live.
    db_.insert(recorder_db::EstimateRow{m.plant_id(), m.trial(), static_cast<std::uint32_t>(t),
                                        m.theta_a_hat()[t]});
  }
  counts_.backfilled += m.theta_a_hat().size();

  r = stored(*s, m.trial());
  s->pending[m.trial()].estimate_trial = m;
  tryTrialRow(m.plant_id(), *s, m.trial(), r);
  return r;
}

std::optional<std::pair<std::uint64_t, std::uint64_t>> RecorderCore::spanOf(
    std::uint32_t plant, PlantState& s, std::int32_t trial) {
  if (const auto it = s.spans.find(trial); it != s.spans.end()) return it->second;
  // Stored by an earlier recorder on this database (a restart).
  for (const recorder_db::PlantTrialRow& row : db_.plant_trial_rows(plant)) {
    if (row.trial != trial) continue;
    s.spans[trial] = {row.start_ns, row.end_ns};
    return s.spans[trial];
  }
  return std::nullopt;
}

Received RecorderCore::onCommandTrial(const ilc::CommandTrial& m) {
  Received r;
  if (deferIfAhead(m.plant_id(), m.trial(), Deferred{{}, {}, {}, m}, r)) return r;
  PlantState* s = accept(m.plant_id(), m.trial(), r);
  if (s == nullptr) return r;
  const auto n = static_cast<std::size_t>(samplesOf(m.trial()));
  const std::pair<const char*, std::size_t> sizes[] = {
      {"sensor_stamp_ns", m.sensor_stamp_ns().size()},
      {"u_fb", m.u_fb().size()},
      {"u_ilc", m.u_ilc().size()},
      {"u", m.u().size()}};
  for (const auto& [name, size] : sizes) {
    if (size != n) {
      return reject(std::string(name) + ".size", std::to_string(size),
                    "expected N = " + std::to_string(n) + " commands");
    }
  }
  if (!finiteSeries(m.u_fb(), "u_fb", r) || !finiteSeries(m.u_ilc(), "u_ilc", r) ||
      !finiteSeries(m.u(), "u", r))
    return r;
  std::uint64_t previous = 0;
  for (std::size_t t = 0; t < n; ++t) {
    const std::uint64_t stamp = m.sensor_stamp_ns()[t];
    if (stamp == 0) continue;
    if (stamp <= previous) {
      return reject("sensor_stamp_ns[" + std::to_string(t) + "]", std::to_string(stamp),
                    "not after the stamp " + std::to_string(previous) +
                        " of an earlier command's sample");
    }
    previous = stamp;
  }
  if (s->commands_filled.count(m.trial()) != 0) {
    return reject("trial", std::to_string(m.trial()),
                  "its command record is stored already (a repeat begins with TRIAL_START)");
  }
  const auto span = spanOf(m.plant_id(), *s, m.trial());
  if (!span) {
    // The plant's record of the attempt is still on its way (another topic): hold this one.
    holdCommands(*s, m);
    return r;
  }
  return fillCommands(*s, m, *span);
}

void RecorderCore::holdCommands(PlantState& s, const ilc::CommandTrial& m) {
  std::vector<ilc::CommandTrial>& list = s.commands_waiting[m.trial()];
  if (list.size() >= kMaxWaitingCommandRecords) list.erase(list.begin());
  list.push_back(m);
}

Received RecorderCore::fillCommands(PlantState& s, const ilc::CommandTrial& m,
                                    std::pair<std::uint64_t, std::uint64_t> span) {
  // The stamps increase (checked): the first and the last non-zero one bound the attempt.
  const std::vector<std::uint64_t>& stamps = m.sensor_stamp_ns();
  std::optional<std::size_t> first, last;
  for (std::size_t t = 0; t < stamps.size(); ++t) {
    if (stamps[t] == 0) continue;
    if (!first) first = t;
    last = t;
  }
  if (first && stamps[*first] > span.second) {
    // A later attempt than the plant's record held: its own PlantTrial is still to come.
    holdCommands(s, m);
    return Received{};
  }
  for (const std::optional<std::size_t>& t : {first, last}) {
    if (t && (stamps[*t] < span.first || stamps[*t] > span.second)) {
      return reject("sensor_stamp_ns[" + std::to_string(*t) + "]", std::to_string(stamps[*t]),
                    "outside trial " + std::to_string(m.trial()) + " as the plant ran it [" +
                        std::to_string(span.first) + ", " + std::to_string(span.second) +
                        "] (a record of another attempt)");
    }
  }
  std::uint64_t offered = 0;
  for (std::size_t t = 0; t < stamps.size(); ++t) {
    if (stamps[t] == 0) continue;  // no command answered sample t
    db_.insert(recorder_db::CommandRow{m.plant_id(), m.trial(), static_cast<std::uint32_t>(t),
                                       stamps[t], m.u_fb()[t], m.u_ilc()[t], m.u()[t]});
    ++offered;
  }
  counts_.backfilled += offered;
  s.commands_filled.insert(m.trial());
  return stored(s, m.trial());
}

void RecorderCore::tryTrialRow(std::uint32_t plant, PlantState& s, std::int32_t trial,
                               Received& r) {
  const auto it = s.pending.find(trial);
  if (it == s.pending.end()) return;
  const Pending& p = it->second;
  if (!p.plant_trial || !p.estimate_trial || p.plant_trial->outcome() != ilc::TRIAL_COMPLETED) {
    return;
  }
  const TrialErrors enc = seriesErrors(reference_, p.plant_trial->theta_a_encoder());
  const TrialErrors est = seriesErrors(reference_, p.estimate_trial->theta_a_hat());
  if (std::isnan(enc.max_abs) || std::isnan(est.max_abs)) {
    r.note = "trial " + std::to_string(trial) +
             ": error metrics undefined (stored as NULL): theta_a_encoder has " +
             std::to_string(p.plant_trial->theta_a_encoder().size()) + " samples, theta_a_hat " +
             std::to_string(p.estimate_trial->theta_a_hat().size()) + " (N + 1 = " +
             std::to_string(N_ + 1) + " finite values each are needed)";
  }
  recorder_db::TrialRow row;
  row.plant_id = plant;
  row.iteration = trial;
  row.start_ns = p.plant_trial->start_ns();
  row.end_ns = p.plant_trial->end_ns();
  row.samples = static_cast<std::uint32_t>(N_);
  row.max_error_encoder = enc.max_abs;
  row.max_error_estimate = est.max_abs;
  row.rms_error_encoder = enc.rms;
  row.rms_error_estimate = est.rms;
  const auto trial0 = s.rows.find(0);
  row.ratio = trial == 0 ? ratioTo(enc.max_abs, enc.max_abs)
                         : ratioTo(enc.max_abs, trial0 == s.rows.end()
                                                    ? kNaN
                                                    : trial0->second.max_error_encoder);
  s.pending.erase(it);
  s.rows[trial] = row;
  db_.insert(row);
  ++counts_.trial_rows;
  r.trial_rows.push_back(trial);
  if (trial == 0) refreshRatios(s, r);
}

void RecorderCore::refreshRatios(PlantState& s, Received& r) {
  const auto trial0 = s.rows.find(0);
  const double base = trial0 == s.rows.end() ? kNaN : trial0->second.max_error_encoder;
  for (auto& [trial, row] : s.rows) {
    const double ratio = ratioTo(row.max_error_encoder, base);
    if (sameValue(ratio, row.ratio)) continue;
    row.ratio = ratio;
    db_.insert(row);
    ++counts_.trial_rows;
    r.trial_rows.push_back(trial);
  }
}

Received RecorderCore::onTrialControl(const ilc::TrialControl& m, std::uint64_t received_ns) {
  Received r;
  // Control messages of any trial >= 0 and of the identification trial are stored
  // (EXPERIMENT_DONE carries K).
  PlantState* served = accept(m.plant_id(), 0, r);
  if (served == nullptr) return r;
  PlantState& s = *served;
  if (!known(ilc::name(m.command()))) {
    return reject("command", std::to_string(static_cast<std::uint32_t>(m.command())),
                  "unknown command");
  }
  if (m.trial() < 0 && !(m.trial() == kIdentificationTrial && n_id_ > 0))
    return reject("trial", std::to_string(m.trial()), "must be >= 0");
  const bool trial_command = m.command() == ilc::TRIAL_RESET || m.command() == ilc::TRIAL_START;
  const int n = samplesOf(m.trial());
  if (trial_command && m.samples() != static_cast<std::uint32_t>(n)) {
    return reject("samples", std::to_string(m.samples()), "expected N = " + std::to_string(n));
  }
  if (trial_command && m.trial() < s.current) {
    return reject("trial", std::to_string(m.trial()),
                  "stale: trial " + std::to_string(s.current) + " is the latest started");
  }
  if (trial_command) s.current = m.trial();
  // EXPERIMENT_DONE carries K: every trial up to K was run, records held for them are due.
  if (m.command() == ilc::EXPERIMENT_DONE && m.trial() > s.current) s.current = m.trial();
  db_.insert(recorder_db::ControlRow{received_ns, m.plant_id(), m.trial(),
                                     ilc::name(m.command()), m.samples()});
  ++counts_.stored;
  // Only a START of a trial started before is a repeat: the first START can reach the recorder
  // after that attempt's own records (control and trial records are different topics, and a
  // lockstep trial is over in tens of milliseconds), and must not delete them.
  const bool first_start =
      m.command() == ilc::TRIAL_START && s.started.insert(m.trial()).second;
  if (m.command() == ilc::TRIAL_START && !first_start && s.with_data.count(m.trial()) != 0) {
    // A repeated trial: its earlier attempt's samples and trial row make way for the new one.
    db_.delete_trial(m.plant_id(), m.trial());
    s.with_data.erase(m.trial());
    for (int topic = 0; topic < 3; ++topic) s.live.erase(std::make_pair(topic, m.trial()));
    s.pending.erase(m.trial());
    s.spans.erase(m.trial());
    s.commands_filled.erase(m.trial());  // (a held command record stays: it may be this attempt's)
    const bool had_row = s.rows.erase(m.trial()) != 0;
    if (had_row && m.trial() == 0) refreshRatios(s, r);
    ++counts_.repeats;
    r.note = "trial " + std::to_string(m.trial()) +
             " is repeated: the data of its earlier attempt was deleted";
  }
  releaseDeferred(m.plant_id(), r);
  return r;
}

Received RecorderCore::onTrialState(const ilc::TrialState& m, std::uint64_t received_ns) {
  Received r;
  // Stored for trial -1 (a plant outside a trial) and every trial up to the next one.
  PlantState* s = accept(m.plant_id(), 0, r);
  if (s == nullptr) return r;
  if (!known(ilc::name(m.phase()))) {
    return reject("phase", std::to_string(static_cast<std::uint32_t>(m.phase())),
                  "unknown phase");
  }
  if (m.trial() < -1) return reject("trial", std::to_string(m.trial()), "must be >= -1");
  if (!futureTrialOk(*s, m.trial(), r)) return r;
  if (m.index() > static_cast<std::uint32_t>(samplesOf(m.trial()))) {
    return reject("index", std::to_string(m.index()),
                  "outside 0 .. N = " + std::to_string(samplesOf(m.trial())));
  }
  db_.insert(recorder_db::TrialStateRow{received_ns, m.plant_id(), m.trial(),
                                        ilc::name(m.phase()), m.index()});
  ++counts_.stored;
  return r;
}

Received RecorderCore::onStatus(const ilc::ServiceStatus& m) {
  if (!known(ilc::name(m.role()))) {
    return reject("role", std::to_string(static_cast<std::uint32_t>(m.role())), "unknown role");
  }
  if (m.ready_trial() < -1) {
    return reject("ready_trial", std::to_string(m.ready_trial()), "must be >= -1");
  }
  if (const auto it = plants_.find(m.plant_id()); it != plants_.end()) {
    Received r;
    if (!futureTrialOk(it->second, m.ready_trial(), r)) {
      r.field = "ready_trial";
      return r;
    }
  }
  db_.insert(recorder_db::StatusRow{m.stamp_ns(), ilc::name(m.role()), m.plant_id(),
                                    m.ready_trial(), m.messages_in(), m.messages_rejected(),
                                    m.messages_out(), m.last_error().to_string()});
  ++counts_.stored;
  return Received{};
}

std::int32_t RecorderCore::highestTrialRow(std::uint32_t plant) const noexcept {
  const auto it = plants_.find(plant);
  if (it == plants_.end() || it->second.rows.empty()) return -1;
  return it->second.rows.rbegin()->first;
}

RecorderCore::FilledRows RecorderCore::filledRows(std::uint32_t plant) {
  FilledRows out;
  const auto it = plants_.find(plant);
  if (it == plants_.end()) return out;
  const PlantState& s = it->second;
  std::uint64_t* const counts[] = {&out.sensor, &out.command, &out.estimate};
  const char* const tables[] = {"sensor", "command", "estimate"};
  for (const std::int32_t trial : s.with_data) {
    for (int topic = 0; topic < 3; ++topic) {
      const std::int64_t rows = db_.count(tables[topic], plant, trial);
      const auto l = s.live.find(std::make_pair(topic, trial));
      const std::int64_t live = l == s.live.end() ? 0 : static_cast<std::int64_t>(l->second.count);
      if (rows > live) *counts[topic] += static_cast<std::uint64_t>(rows - live);
    }
  }
  return out;
}

bool RecorderCore::hasCommandRecord(std::uint32_t plant, std::int32_t trial) const noexcept {
  const auto it = plants_.find(plant);
  return it != plants_.end() && it->second.commands_filled.count(trial) != 0;
}

std::int32_t RecorderCore::highestIlcInput(std::uint32_t plant) const noexcept {
  const auto it = plants_.find(plant);
  return it == plants_.end() ? -1 : it->second.highest_input;
}

std::vector<recorder_db::TrialRow> RecorderCore::trialRows(std::uint32_t plant) const {
  std::vector<recorder_db::TrialRow> out;
  const auto it = plants_.find(plant);
  if (it == plants_.end()) return out;
  for (const auto& [trial, row] : it->second.rows) {
    (void)trial;
    out.push_back(row);
  }
  return out;
}

}  // namespace flexarm::recorder
