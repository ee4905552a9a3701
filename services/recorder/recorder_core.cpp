#include "recorder/recorder_core.hpp"

#include <algorithm>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "flexarm_idl/names.hpp"
#include "protocol/record_checks.hpp"
#include "reference/s_curve.hpp"

namespace flexarm::recorder {
namespace {

std::string joined(const std::vector<std::uint32_t>& v) {
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) out += (i > 0 ? "," : "") + std::to_string(v[i]);
  return out;
}

std::uint32_t identificationSamplesOf(const ExperimentConfig& cfg) {
  try {
    return static_cast<std::uint32_t>(cfg.identificationSamples());
  } catch (const std::invalid_argument&) {
    return 0;  // trial -1 is refused
  }
}

TrialBounds boundsOf(const ExperimentConfig& cfg, int iterations) {
  TrialBounds b;
  const int K = iterations >= 0 ? iterations : cfg.ilc.iterations;
  if (K < 0) {
    throw std::invalid_argument("RecorderCore: iterations K = " + std::to_string(K) +
                                ": must be >= 0");
  }
  b.iterations = lastTrialNumber(cfg.ilc.law, K);
  b.samples = static_cast<std::uint32_t>(cfg.trialSamples());
  b.identification_samples = identificationSamplesOf(cfg);
  return b;
}

}  // namespace

RecorderCore::RecorderCore(recorder_db::RunDatabase& db, const ExperimentConfig& cfg,
                           std::set<std::uint32_t> plants, int iterations)
    : db_(db),
      bounds_(boundsOf(cfg, iterations)),
      learning_iterations_(iterations >= 0 ? iterations : cfg.ilc.iterations),
      T_(cfg.sample_time),
      u_max_(cfg.controller.ilcLimit()),
      u_max_key_(cfg.controller.ilcLimitKey()),
      reference_(sampleSCurve(cfg.reference, cfg.sample_time).angle) {
  for (const std::uint32_t p : plants) {
    auto source = [this, p](const protocol::AttemptId& id, AttemptBook::Series which) {
      return storedSeries(p, id, which);
    };
    PlantState& s =
        plants_.emplace(p, PlantState{AttemptBook(p, reference_, source)}).first->second;
    // A restarted recorder: what an earlier one stored on this database.
    AttemptBook::Stored rows{db_.attempt_rows(p), db_.plant_trial_rows(p),
                             db_.estimate_trial_rows(p), db_.command_trial_rows(p),
                             db_.trial_rows(p)};
    counts_.resumed_rows += rows.trial_rows.size();
    Received ignored;
    apply(s.book.resume(rows), ignored);
    for (std::int32_t k = 0; k <= bounds_.iterations + 1; ++k)
      if (db_.count("ilc_input", p, k) > 0) s.highest_input = k;
  }
}

std::vector<double> RecorderCore::storedSeries(std::uint32_t plant, const protocol::AttemptId& id,
                                               AttemptBook::Series which) {
  std::vector<double> out;
  if (which == AttemptBook::Series::kEncoder) {
    for (const auto& row : db_.sensor_rows(plant, id.trial, id.attempt))
      out.push_back(row.theta_a_encoder);
  } else {
    for (const auto& row : db_.trial_estimate_rows(plant, id.trial, id.attempt))
      out.push_back(row.theta_a_hat);
  }
  return out;
}

void RecorderCore::writeMeta(const RunMeta& meta) {
  db_.set_meta("config_path", meta.config_path);
  db_.set_meta("config", meta.config_text);
  db_.set_meta("seed", std::to_string(meta.seed));
  db_.set_meta("started_at", meta.started_at);
  db_.set_meta("domain", std::to_string(meta.domain));
  db_.set_meta("samples", std::to_string(bounds_.samples));
  db_.set_meta("identification_samples", std::to_string(bounds_.identification_samples));
  db_.set_meta("iterations", std::to_string(learning_iterations_));
  db_.set_meta("last_trial", std::to_string(bounds_.iterations));
  std::ostringstream T;
  T.precision(17);
  T << T_;
  db_.set_meta("sample_time", T.str());
  std::string ids;
  for (const auto& entry : plants_) ids += (ids.empty() ? "" : ",") + std::to_string(entry.first);
  db_.set_meta("plant_ids", ids);
}

RecorderCore::PlantState* RecorderCore::served(std::uint32_t plant, Received& r) {
  const auto it = plants_.find(plant);
  if (it != plants_.end()) return &it->second;
  ++counts_.other_plant;
  r.verdict = Verdict::kOtherPlant;
  return nullptr;
}

Received RecorderCore::reject(protocol::Rejection why) {
  ++counts_.rejected;
  Received r;
  r.verdict = Verdict::kRejected;
  r.rejection = std::move(why);
  return r;
}

Received RecorderCore::stored(Received r, bool written) {
  r.verdict = written ? Verdict::kStored : Verdict::kAlreadyStored;
  ++(written ? counts_.stored : counts_.already_stored);
  return r;
}

void RecorderCore::apply(AttemptBook::Changes changes, Received& r) {
  for (const recorder_db::AttemptRow& row : changes.attempts) {
    db_.insert(row);
    ++counts_.attempt_rows;
  }
  for (const recorder_db::TrialRow& row : changes.trial_rows) {
    db_.insert(row);
    ++counts_.trial_rows;
    r.trial_rows.push_back(row.iteration);
    r.plant = row.plant_id;
  }
  for (std::string& note : changes.notes) r.notes.push_back(std::move(note));
}

template <typename Row>
Received RecorderCore::live(PlantState& s, LiveOrder::Topic topic, const protocol::AttemptId& id,
                            std::uint32_t index, std::uint64_t stamp,
                            const std::array<double, 3>& values, const Row& row) {
  protocol::Rejection why;
  switch (live_.next(row.plant_id, topic, id, index, stamp, values, why)) {
    case LiveOrder::Result::kRepeat: {
      ++counts_.repeats_live;
      Received r;
      r.verdict = Verdict::kRepeat;
      return r;
    }
    case LiveOrder::Result::kRejected:
      return reject(std::move(why));
    case LiveOrder::Result::kNext:
      break;
  }
  Received r;
  const bool written = db_.insert(row);
  if (!s.book.known(id)) apply(s.book.seen(id), r);
  return stored(std::move(r), written);
}

Received RecorderCore::onSensor(const ilc::SensorSample& m) {
  Received r;
  PlantState* s = served(m.plant_id(), r);
  if (s == nullptr) return r;
  if (auto why = checkAttemptOf(bounds_, protocol::topic::kSensor, m.trial(), m.attempt()))
    return reject(*why);
  if (auto why = protocol::checkSensorSample(m, bounds_.samplesOf(m.trial()))) return reject(*why);
  return live(*s, LiveOrder::Topic::kSensor, {m.trial(), m.attempt()}, m.index(), m.stamp_ns(),
              {m.theta_m(), m.arm_acc(), m.theta_a_encoder()},
              recorder_db::SensorRow{m.plant_id(), m.trial(), m.attempt(), m.index(), m.stamp_ns(),
                                     m.theta_m(), m.arm_acc(), m.theta_a_encoder()});
}

Received RecorderCore::onCommand(const ilc::ActuatorCommand& m) {
  Received r;
  PlantState* s = served(m.plant_id(), r);
  if (s == nullptr) return r;
  if (auto why = checkAttemptOf(bounds_, protocol::topic::kCommand, m.trial(), m.attempt()))
    return reject(*why);
  if (auto why = protocol::checkActuatorCommand(m, bounds_.samplesOf(m.trial())))
    return reject(*why);
  if (auto why = checkAnswersASample(m)) return reject(*why);
  return live(*s, LiveOrder::Topic::kCommand, {m.trial(), m.attempt()}, m.index(),
              m.sensor_stamp_ns(), {m.u(), m.u_fb(), m.u_ilc()},
              recorder_db::CommandRow{m.plant_id(), m.trial(), m.attempt(), m.index(),
                                      m.sensor_stamp_ns(), m.u_fb(), m.u_ilc(), m.u()});
}

Received RecorderCore::onArmEstimate(const ilc::ArmAngleEstimate& m) {
  Received r;
  PlantState* s = served(m.plant_id(), r);
  if (s == nullptr) return r;
  if (auto why = checkAttemptOf(bounds_, protocol::topic::kArmEstimate, m.trial(), m.attempt()))
    return reject(*why);
  if (auto why = protocol::checkArmAngleEstimate(m, bounds_.samplesOf(m.trial())))
    return reject(*why);
  return live(
      *s, LiveOrder::Topic::kArmEstimate, {m.trial(), m.attempt()}, m.index(), 0,
      {m.theta_a_hat(), 0.0, 0.0},
      recorder_db::EstimateRow{m.plant_id(), m.trial(), m.attempt(), m.index(), m.theta_a_hat()});
}

Received RecorderCore::onIlcInput(const ilc::IlcInput& m) {
  Received r;
  PlantState* s = served(m.plant_id(), r);
  if (s == nullptr) return r;
  if (auto why = checkIteration(bounds_, m.iteration())) return reject(*why);
  if (auto why = protocol::checkIlcInput(m, bounds_.samples, T_, u_max_, u_max_key_))
    return reject(*why);
  bool written = false;
  for (std::size_t t = 0; t < m.u().size(); ++t) {
    written |= db_.insert(recorder_db::IlcInputRow{m.plant_id(), m.iteration(),
                                                   static_cast<std::uint32_t>(t), m.u()[t]});
  }
  s->highest_input = std::max(s->highest_input, m.iteration());
  return stored(std::move(r), written);
}

Received RecorderCore::onPlantTrial(const ilc::PlantTrial& m) {
  Received r;
  PlantState* s = served(m.plant_id(), r);
  if (s == nullptr) return r;
  if (auto why = checkAttemptOf(bounds_, protocol::topic::kPlantTrial, m.trial(), m.attempt()))
    return reject(*why);
  if (auto why = protocol::checkPlantTrial(m, bounds_.samplesOf(m.trial()))) return reject(*why);
  const bool written = db_.insert(recorder_db::PlantTrialRow{
      m.plant_id(), m.trial(), m.attempt(), ilc::name(m.outcome()), m.start_ns(), m.end_ns(),
      m.missed_commands(), m.reason().to_string(), static_cast<std::uint32_t>(m.theta_m().size())});
  if (written) {
    // The gaps of this attempt's sensor rows: a row per index all three series reach
    // (stamp_ns 0: not received live); the live rows stay.
    const std::size_t filled =
        std::min({m.theta_m().size(), m.arm_acc().size(), m.theta_a_encoder().size()});
    for (std::size_t t = 0; t < filled; ++t) {
      db_.insert(recorder_db::SensorRow{m.plant_id(), m.trial(), m.attempt(),
                                        static_cast<std::uint32_t>(t), 0, m.theta_m()[t],
                                        m.arm_acc()[t], m.theta_a_encoder()[t]});
    }
    counts_.backfilled += filled;
    for (std::size_t t = 0; t < m.u().size(); ++t) {
      db_.insert(recorder_db::AppliedInputRow{m.plant_id(), m.trial(), m.attempt(),
                                              static_cast<std::uint32_t>(t), m.u()[t]});
    }
  }
  apply(s->book.plantRecord({m.trial(), m.attempt()}, m.outcome() == ilc::TRIAL_COMPLETED,
                            m.reason().to_string(), m.start_ns(), m.end_ns(), m.theta_a_encoder()),
        r);
  return stored(std::move(r), written);
}

Received RecorderCore::onEstimateTrial(const ilc::EstimateTrial& m) {
  Received r;
  PlantState* s = served(m.plant_id(), r);
  if (s == nullptr) return r;
  if (auto why = checkAttemptOf(bounds_, protocol::topic::kEstimateTrial, m.trial(), m.attempt()))
    return reject(*why);
  if (auto why = protocol::checkEstimateTrial(m, bounds_.samplesOf(m.trial()))) return reject(*why);
  const std::vector<std::uint32_t> missing(m.missing().begin(), m.missing().end());
  const bool written = db_.insert(
      recorder_db::EstimateTrialRow{m.plant_id(), m.trial(), m.attempt(), m.estimator().to_string(),
                                    static_cast<std::uint32_t>(m.theta_a_hat().size()),
                                    static_cast<std::uint32_t>(missing.size()), joined(missing)});
  if (written) {
    for (std::size_t t = 0; t < m.theta_a_hat().size(); ++t) {
      const auto idx = static_cast<std::uint32_t>(t);
      db_.insert(recorder_db::TrialEstimateRow{m.plant_id(), m.trial(), m.attempt(), idx,
                                               m.theta_a_hat()[t]});
      // The gaps of this attempt's live estimates; the live rows stay.
      db_.insert(
          recorder_db::EstimateRow{m.plant_id(), m.trial(), m.attempt(), idx, m.theta_a_hat()[t]});
    }
    counts_.backfilled += m.theta_a_hat().size();
  }
  apply(s->book.estimateRecord({m.trial(), m.attempt()}, m.theta_a_hat()), r);
  return stored(std::move(r), written);
}

Received RecorderCore::onCommandTrial(const ilc::CommandTrial& m) {
  Received r;
  PlantState* s = served(m.plant_id(), r);
  if (s == nullptr) return r;
  if (auto why = checkAttemptOf(bounds_, protocol::topic::kCommandTrial, m.trial(), m.attempt()))
    return reject(*why);
  if (auto why = protocol::checkCommandTrial(m, bounds_.samplesOf(m.trial()))) return reject(*why);
  const std::vector<std::uint64_t>& stamps = m.sensor_stamp_ns();
  // A command answers the sample it was computed from (the plant applies it only then): a
  // record whose stamps contradict a sample of its attempt received live is no record of that
  // attempt's commands (not the controller's, or garbled), and fills nothing.
  for (const recorder_db::SensorRow& row : db_.sensor_rows(m.plant_id(), m.trial(), m.attempt())) {
    if (row.stamp_ns == 0 || row.idx >= stamps.size() || stamps[row.idx] == 0 ||
        stamps[row.idx] == row.stamp_ns)
      continue;
    return reject(protocol::Rejection{
        protocol::topic::kCommandTrial, "sensor_stamp_ns[" + std::to_string(row.idx) + "]",
        std::to_string(stamps[row.idx]),
        "answers no sample of trial " + std::to_string(m.trial()) + " attempt " +
            std::to_string(m.attempt()) + ": sample " + std::to_string(row.idx) + " was stamped " +
            std::to_string(row.stamp_ns)});
  }
  const auto answered =
      static_cast<std::uint32_t>(stamps.size() - std::count(stamps.begin(), stamps.end(), 0u));
  const bool written = db_.insert(recorder_db::CommandTrialRow{
      m.plant_id(), m.trial(), m.attempt(), static_cast<std::uint32_t>(stamps.size()), answered});
  if (written) {
    // The gaps of this attempt's live commands: every sample a command answered.
    for (std::size_t t = 0; t < stamps.size(); ++t) {
      if (stamps[t] == 0) continue;
      db_.insert(recorder_db::CommandRow{m.plant_id(), m.trial(), m.attempt(),
                                         static_cast<std::uint32_t>(t), stamps[t], m.u_fb()[t],
                                         m.u_ilc()[t], m.u()[t]});
    }
    counts_.backfilled += answered;
  }
  apply(s->book.commandRecord({m.trial(), m.attempt()}), r);
  return stored(std::move(r), written);
}

Received RecorderCore::onTrialControl(const ilc::TrialControl& m, std::uint64_t received_ns) {
  Received r;
  PlantState* s = served(m.plant_id(), r);
  if (s == nullptr) return r;
  if (auto why = checkTrial(bounds_, protocol::topic::kTrialControl, m.trial()))
    return reject(*why);
  if (auto why = protocol::checkTrialControl(m, bounds_.samplesOf(m.trial()))) return reject(*why);
  const bool written = db_.insert(recorder_db::ControlRow{
      received_ns, m.plant_id(), m.trial(), m.attempt(), ilc::name(m.command()), m.samples(),
      ilc::name(m.purpose()), m.iteration()});
  // A command of an attempt (EXPERIMENT_DONE names K, no attempt): the attempt is known.
  if (m.attempt() >= 1 && m.command() != ilc::EXPERIMENT_DONE)
    apply(s->book.seen({m.trial(), m.attempt()}), r);
  return stored(std::move(r), written);
}

Received RecorderCore::onTrialState(const ilc::TrialState& m, std::uint64_t received_ns) {
  Received r;
  PlantState* s = served(m.plant_id(), r);
  if (s == nullptr) return r;
  // An idle plant is in no attempt (and reports trial -1 before its first RESET).
  const bool of_attempt = m.phase() != ilc::PHASE_IDLE;
  if (auto why = of_attempt ? checkTrial(bounds_, protocol::topic::kTrialState, m.trial())
                            : checkStateTrial(bounds_, m.trial()))
    return reject(*why);
  if (auto why = protocol::checkTrialState(m, bounds_.samplesOf(m.trial()))) return reject(*why);
  const bool written = db_.insert(recorder_db::TrialStateRow{
      received_ns, m.plant_id(), m.trial(), m.attempt(), ilc::name(m.phase()), m.index()});
  if (of_attempt) apply(s->book.seen({m.trial(), m.attempt()}), r);
  return stored(std::move(r), written);
}

Received RecorderCore::onStatus(const ilc::ServiceStatus& m) {
  if (auto why = checkStatus(bounds_, m)) return reject(*why);
  const bool written = db_.insert(recorder_db::StatusRow{
      m.stamp_ns(), ilc::name(m.role()), m.plant_id(), m.ready_trial(), m.messages_in(),
      m.messages_rejected(), m.messages_out(), m.last_error().to_string()});
  return stored(Received{}, written);
}

std::int32_t RecorderCore::highestTrialRow(std::uint32_t plant) const noexcept {
  const auto it = plants_.find(plant);
  if (it == plants_.end() || it->second.book.trialRows().empty()) return -1;
  return it->second.book.trialRows().rbegin()->first;
}

std::vector<std::int32_t> RecorderCore::missingTrials(std::uint32_t plant,
                                                      std::int32_t last) const {
  std::vector<std::int32_t> out;
  const auto it = plants_.find(plant);
  for (std::int32_t k = 0; k <= last; ++k) {
    if (it == plants_.end() || it->second.book.trialRows().count(k) == 0) out.push_back(k);
  }
  return out;
}

bool RecorderCore::hasCommandRecord(std::uint32_t plant, std::int32_t trial) const noexcept {
  const auto it = plants_.find(plant);
  if (it == plants_.end()) return false;
  const std::optional<std::uint32_t> used = it->second.book.used(trial);
  return used && it->second.book.hasCommandRecord({trial, *used});
}

std::int32_t RecorderCore::highestIlcInput(std::uint32_t plant) const noexcept {
  const auto it = plants_.find(plant);
  return it == plants_.end() ? -1 : it->second.highest_input;
}

RecorderCore::FilledRows RecorderCore::filledRows(std::uint32_t plant) {
  FilledRows out;
  const auto it = plants_.find(plant);
  if (it == plants_.end()) return out;
  const std::pair<LiveOrder::Topic, const char*> tables[] = {
      {LiveOrder::Topic::kSensor, "sensor"},
      {LiveOrder::Topic::kCommand, "command"},
      {LiveOrder::Topic::kArmEstimate, "estimate"}};
  std::uint64_t* const counts[] = {&out.sensor, &out.command, &out.estimate};
  for (const protocol::AttemptId& id : it->second.book.attempts()) {
    for (std::size_t i = 0; i < 3; ++i) {
      const std::int64_t rows = db_.count(tables[i].second, plant, id.trial, id.attempt);
      const auto live = static_cast<std::int64_t>(live_.stored(plant, tables[i].first, id));
      if (rows > live) *counts[i] += static_cast<std::uint64_t>(rows - live);
    }
  }
  return out;
}

std::vector<recorder_db::TrialRow> RecorderCore::trialRows(std::uint32_t plant) const {
  std::vector<recorder_db::TrialRow> out;
  const auto it = plants_.find(plant);
  if (it == plants_.end()) return out;
  for (const auto& entry : it->second.book.trialRows()) out.push_back(entry.second);
  return out;
}

const AttemptBook* RecorderCore::book(std::uint32_t plant) const noexcept {
  const auto it = plants_.find(plant);
  return it == plants_.end() ? nullptr : &it->second.book;
}

}  // namespace flexarm::recorder
