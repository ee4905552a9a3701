#include "recorder/recorder_node.hpp"

#include <spdlog/spdlog.h>

#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "dds/topics.hpp"
#include "node/percentile.hpp"
#include "protocol/plant_ids.hpp"

namespace flexarm::recorder {
namespace {

using protocol::formatIndices;

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("recorder: cannot read the config file '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string utcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

recorder_db::RunDatabase openDatabase(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::exists(path, ec) && std::filesystem::file_size(path, ec) > 0) {
    spdlog::warn("{} exists: adding this run's rows to it (one file per run is the rule)", path);
  }
  return recorder_db::RunDatabase(path);
}

std::vector<std::uint32_t> servedPlants(const node::ServiceOptions& options,
                                        const std::vector<std::uint32_t>& plants) {
  return plants.empty() ? std::vector<std::uint32_t>{options.plant_id} : plants;
}

}  // namespace

RecorderNode::RecorderNode(const node::ServiceOptions& options, const std::string& db_path,
                           int iterations, const std::vector<std::uint32_t>& plants,
                           const McapSettings& mcap)
    : plants_(servedPlants(options, plants)),
      ownership_(std::set<std::uint32_t>(plants.begin(), plants.end())),
      db_(openDatabase(db_path)),
      core_(db_, options.config, std::set<std::uint32_t>(plants_.begin(), plants_.end()),
            iterations),
      notifier_(std::make_shared<dds::Notifier>()),
      participant_(options.ddsOptions()),
      sensor_(participant_, dds::topic::kSensor, dds::profile::kRecorderReader,
              dds::ReaderMode::Queue, notifier_),
      command_(participant_, dds::topic::kCommand, dds::profile::kRecorderReader,
               dds::ReaderMode::Queue, notifier_),
      estimate_(participant_, dds::topic::kArmEstimate, dds::profile::kRecorderReader,
                dds::ReaderMode::Queue, notifier_),
      ilc_input_(participant_, dds::topic::kIlcInput, dds::profile::kRecorderTrialReader,
                 dds::ReaderMode::Queue, notifier_),
      plant_trial_(participant_, dds::topic::kPlantTrial, dds::profile::kRecorderTrialReader,
                   dds::ReaderMode::Queue, notifier_),
      estimate_trial_(participant_, dds::topic::kEstimateTrial, dds::profile::kRecorderTrialReader,
                      dds::ReaderMode::Queue, notifier_),
      command_trial_(participant_, dds::topic::kCommandTrial, dds::profile::kRecorderTrialReader,
                     dds::ReaderMode::Queue, notifier_),
      trial_state_(participant_, dds::topic::kTrialState, dds::profile::kControlReader,
                   dds::ReaderMode::Queue, notifier_),
      control_(participant_, dds::topic::kTrialControl, dds::profile::kControlReader,
               dds::ReaderMode::Queue, notifier_),
      status_(participant_, dds::topic::kStatus, dds::profile::kStatusReader,
              dds::ReaderMode::Queue, notifier_),
      diagnostics_(participant_, dds::topic::kPlantDiagnostics, dds::profile::kControlReader,
                   dds::ReaderMode::Queue, notifier_) {
  for (std::uint32_t p : plants_) {
    served_[p].reporter =
        std::make_unique<node::StatusReporter>(participant_, ilc::ROLE_RECORDER, p);
  }
  reporter_ = served_.at(plants_.front()).reporter.get();
  RunMeta meta;
  meta.config_path = options.config_path;
  meta.config_text = readFile(options.config_path);
  meta.seed = options.config.simulator.seed;
  meta.started_at = utcNow();
  meta.domain = options.domain_id;
  core_.writeMeta(meta);
  db_.flush();
  last_commit_ = Clock::now();
  if (mcap.enabled) {
    try {
      McapOptions o;
      o.compression = mcap.compression;
      mcap_ = std::make_unique<McapRecording>(mcapPathBeside(db_path), o);
      spdlog::info("recording every topic to {} (MCAP, chunks compressed with {})", mcap_->path(),
                   mcap.compression == McapCompression::kNone
                       ? "nothing"
                       : mcapCompressionName(mcap.compression));
    } catch (const std::exception& e) {
      spdlog::error("no MCAP file: {} (run.db is written as usual)", e.what());
    }
  }
  spdlog::info("recording plant{} {} to {} (trials -1 .. K = {}, N = {}, domain {})",
               plants_.size() > 1 ? "s" : "", formatIndices(plants_, 64), db_path,
               core_.iterations(), core_.samples(), options.domain_id);
  if (core_.counts().resumed_rows > 0) {
    spdlog::warn(
        "{} already holds {} trial rows: a restarted recorder resumes; trials missed "
        "meanwhile are back-filled from the trial records, history replayed to it is "
        "counted as already stored",
        db_path, core_.counts().resumed_rows);
  }
  for (auto& [plant, served] : served_) {
    // ready_trial: the highest trial row (-1: up, no trial row yet)
    if (core_.highestTrialRow(plant) >= 0) {
      spdlog::info("plant {}: trial rows up to trial {} already", plant,
                   core_.highestTrialRow(plant));
      served.reporter->setReadyTrial(core_.highestTrialRow(plant));
    }
    served.reporter->publish();
  }
}

template <class T>
void RecorderNode::record(std::string_view topic, const dds::FromWriter<T>& m) {
  if (!mcap_ || mcap_->failed()) return;
  mcap_->write(topic, m.sample, m.reception_ns, m.source_timestamp_ns);
  noteMcapFailure();
}

void RecorderNode::noteMcapFailure() {
  if (!mcap_ || !mcap_->failed() || mcap_failure_logged_) return;
  mcap_failure_logged_ = true;
  spdlog::error(
      "{}: {}; no more MCAP from here ({} messages in {} complete chunks before), run.db is "
      "written as usual",
      mcap_->path(), mcap_->error(), mcap_->messageCount(), mcap_->chunkCount());
}

std::string RecorderNode::metaKey(const char* name, std::uint32_t plant) {
  return plant == 0 ? std::string(name) : std::string(name) + "." + std::to_string(plant);
}

void RecorderNode::handle(const Received& r, const char* topic) {
  switch (r.verdict) {
    case Verdict::kStored:
    case Verdict::kAlreadyStored:  // counted by the core (a replay); may still change a status
      break;
    case Verdict::kOtherPlant:
      return;  // counted by the core; several plants may share a domain
    case Verdict::kRepeat:
      return;  // counted by the core; stored once
    case Verdict::kRejected:
      reporter_->reject(r.rejection.topic.empty() ? topic : r.rejection.topic, r.rejection.field,
                        r.rejection.value, r.rejection.why);
      return;
  }
  for (const std::string& note : r.notes) spdlog::info("{}", note);
  if (r.trial_rows.empty()) return;
  commit_now_ = true;
  for (const recorder_db::TrialRow& row : core_.trialRows(r.plant)) {
    for (std::int32_t k : r.trial_rows) {
      if (row.iteration != k) continue;
      spdlog::info(
          "{}trial {} row (attempt {}): max|e| {:.4e} rad (encoder), {:.4e} rad "
          "(estimate); rms {:.4e} / {:.4e}; ratio {}",
          plants_.size() > 1 ? fmt::format("plant {} ", r.plant) : std::string(), k, row.attempt,
          row.max_error_encoder, row.max_error_estimate, row.rms_error_encoder,
          row.rms_error_estimate,
          std::isnan(row.ratio) ? std::string("unknown (no trial 0 yet)")
                                : fmt::format("{:.4f}", row.ratio));
    }
  }
}

void RecorderNode::logAttempts(std::uint32_t plant) {
  for (const recorder_db::AttemptRow& a : db_.attempt_rows(plant)) {
    if (a.status == "used") continue;
    spdlog::info("plant {} trial {} attempt {}: {}{} (its rows stay in the database)", plant,
                 a.trial, a.attempt, a.status,
                 a.reason.empty() ? std::string() : " (" + a.reason + ")");
  }
}

std::size_t RecorderNode::drainAll() {
  std::size_t n = 0;
  // The loop samples first, then the trial-level records, then control. Every message names
  // its attempt, so the rows do not depend on the order; but a CommandTrial is checked against
  // the live samples of its attempt stored so far (RecorderCore::onCommandTrial), so the
  // samples that came before a record must be stored before it is looked at: a forged record
  // sent just after an attempt's first sample (flexarm-inject's no_such_attempt) was taken
  // for the attempt's commands when it was handled first.
  const std::uint64_t taken_ns = node::monotonicNs();
  bool trial_end = false;  // a trial's record or its end: the MCAP chunk is written
  for (const auto& f : sensor_.drain_with_writers()) {
    record(dds::topic::kSensor, f);
    const ilc::SensorSample& m = f.sample;
    const Received r = core_.onSensor(m);
    // The lag of the samples stored: a sample the plant published again (no command within
    // 200 ms, a loaded machine) is the same sample, not one more.
    if (r.verdict == Verdict::kStored && m.stamp_ns() > 0 && m.stamp_ns() <= taken_ns)
      sensor_lag_ns_.push_back(taken_ns - m.stamp_ns());
    handle(r, "sensor");
    ++n;
  }
  for (const auto& f : command_.drain_with_writers()) {
    record(dds::topic::kCommand, f);
    handle(core_.onCommand(f.sample), "command");
    ++n;
  }
  for (const auto& f : estimate_.drain_with_writers()) {
    record(dds::topic::kArmEstimate, f);
    handle(core_.onArmEstimate(f.sample), "arm_estimate");
    ++n;
  }
  for (const auto& f : ilc_input_.drain_with_writers()) {
    record(dds::topic::kIlcInput, f);
    handle(core_.onIlcInput(f.sample), "ilc_input");
    ++n;
  }
  for (const auto& f : plant_trial_.drain_with_writers()) {
    record(dds::topic::kPlantTrial, f);
    trial_end = true;
    handle(core_.onPlantTrial(f.sample), "plant_trial");
    ++n;
  }
  for (const auto& f : estimate_trial_.drain_with_writers()) {
    record(dds::topic::kEstimateTrial, f);
    handle(core_.onEstimateTrial(f.sample), "estimate_trial");
    ++n;
  }
  for (const auto& f : command_trial_.drain_with_writers()) {
    record(dds::topic::kCommandTrial, f);
    handle(core_.onCommandTrial(f.sample), "command_trial");
    ++n;
  }
  for (const auto& f : control_.drain_with_writers()) {
    record(dds::topic::kTrialControl, f);
    const ilc::TrialControl& m = f.sample;
    if (m.command() == ilc::TRIAL_STOP || m.command() == ilc::TRIAL_ABORT ||
        m.command() == ilc::EXPERIMENT_DONE)
      trial_end = true;
    handle(core_.onTrialControl(m, node::monotonicNs()), "trial_control");
    const auto it = served_.find(m.plant_id());
    if (it != served_.end() && m.command() == ilc::EXPERIMENT_DONE) {
      Served& s = it->second;
      s.last_trial = m.trial();
      if (!s.done_at) {
        spdlog::info("plant {}: EXPERIMENT_DONE after trial {}: draining for {} ms", m.plant_id(),
                     m.trial(), kDrainTime.count());
        s.done_at = Clock::now();
      }
    }
    ++n;
  }
  for (const auto& f : trial_state_.drain_with_writers()) {
    record(dds::topic::kTrialState, f);
    handle(core_.onTrialState(f.sample, node::monotonicNs()), "trial_state");
    ++n;
  }
  for (const auto& f : status_.drain_with_writers()) {
    record(dds::topic::kStatus, f);
    const ilc::ServiceStatus& m = f.sample;
    if (m.role() == ilc::ROLE_PLANT) {
      const protocol::PlantOwnership::Observation o =
          ownership_.observe(m.plant_id(), f.writer.text());
      using Verdict = protocol::PlantOwnership::Verdict;
      if (o.verdict == Verdict::kConflict || o.verdict == Verdict::kOutside) {
        spdlog::error("{}", o.message);
        if (fatal_.empty()) fatal_ = o.message;
      } else if (o.verdict == Verdict::kTakenOver) {
        spdlog::info("plant {} is now participant {} (was {}: restarted)", m.plant_id(), o.second,
                     o.first);
      }
    }
    handle(core_.onStatus(m), "status");
    ++n;
  }
  // The plant's timing diagnostics go to run.mcap only (run.db has no table for them; the
  // supervisor prints them per trial on the realtime clock).
  for (const auto& f : diagnostics_.drain_with_writers()) {
    record(dds::topic::kPlantDiagnostics, f);
    ++n;
  }
  if (trial_end && mcap_) {
    mcap_->flushChunk();
    noteMcapFailure();
  }
  reporter_->countIn(n);
  return n;
}

std::string RecorderNode::recordsOwed(std::uint32_t plant, const Served& s) const {
  std::string owed;
  if (s.last_trial >= 0 && core_.highestIlcInput(plant) <= core_.highestTrialRow(plant))
    owed = fmt::format("ILC input after trial {}", core_.highestTrialRow(plant));
  if (!core_.hasCommandRecord(plant, s.last_trial))
    owed += fmt::format("{}command record of trial {}", owed.empty() ? "" : ", ", s.last_trial);
  return owed;
}

bool RecorderNode::allFinished() {
  bool all = true;
  for (auto& [plant, s] : served_) {
    if (!s.finished && s.done_at) {
      const auto waited = Clock::now() - *s.done_at;
      const std::string owed = recordsOwed(plant, s);
      if (waited >= kDrainLimit || (waited >= kDrainTime && owed.empty())) {
        if (!owed.empty()) {
          spdlog::warn("plant {}: EXPERIMENT_DONE: within {} ms came no {}", plant,
                       kDrainLimit.count(), owed);
        }
        s.finished = true;
      }
    }
    all = all && s.finished;
  }
  return all;
}

void RecorderNode::commit() {
  db_.flush();
  commit_now_ = false;
  last_commit_ = Clock::now();
  for (auto& [plant, s] : served_) {
    const std::int32_t highest = core_.highestTrialRow(plant);
    if (highest != s.reporter->readyTrial()) s.reporter->setReadyTrial(highest);
  }
}

int RecorderNode::run() {
  for (;;) {
    const std::uint64_t seen = notifier_->generation();
    drainAll();
    if (commit_now_ ||
        (db_.pending() > 0 && Clock::now() - last_commit_ >= std::chrono::seconds(1))) {
      commit();
    }
    for (auto& [plant, s] : served_) s.reporter->tick();
    if (node::stopRequested() || allFinished() || !fatal_.empty()) break;
    notifier_->wait_for_change(seen, std::chrono::milliseconds(50));
  }
  drainAll();
  for (const auto& [plant, s] : served_) closePlant(plant, s);
  writeLag();
  commit();
  if (mcap_) {
    mcap_->close();
    noteMcapFailure();
    if (!mcap_->failed())
      spdlog::info("{}: {} messages in {} chunks, closed{}", mcap_->path(), mcap_->messageCount(),
                   mcap_->chunkCount(),
                   mcap_->skippedCount() == 0
                       ? std::string()
                       : fmt::format(" ({} samples did not serialize)", mcap_->skippedCount()));
  }
  const RecorderCounts& c = core_.counts();
  std::string last_rows;
  for (std::uint32_t p : plants_)
    last_rows += fmt::format("{}{}", last_rows.empty() ? "" : ", ", core_.highestTrialRow(p));
  spdlog::info(
      "recorder for plant{} {} stops: {} messages stored, {} already stored "
      "(replays), {} rejected, {} for other plants, {} live samples received again, "
      "{} rows offered from trial records, {} trial row writes, {} attempt status "
      "writes; last trial row {}",
      plants_.size() > 1 ? "s" : "", formatIndices(plants_, 64), c.stored, c.already_stored,
      c.rejected, c.other_plant, c.repeats_live, c.backfilled, c.trial_rows, c.attempt_rows,
      last_rows);
  if (!db_.integrity_ok()) {
    spdlog::error("{}: integrity check failed", db_.path());
    return 1;
  }
  if (!fatal_.empty()) {
    spdlog::error("stopped: {}", fatal_);
    return 2;
  }
  return 0;
}

void RecorderNode::writeLag() {
  const std::size_t n = sensor_lag_ns_.size();
  const auto ms = [&](double p) {
    return 1e-6 * static_cast<double>(node::nearestRankPercentile(sensor_lag_ns_, p));
  };
  const double p50 = ms(50.0), p99 = ms(99.0), max = ms(100.0);
  db_.set_meta("recorder_lag_ms",
               fmt::format("p50={:.3f},p99={:.3f},max={:.3f},samples={}", p50, p99, max, n));
  spdlog::info(
      "sensor samples from their stamp to the recorder: p50 {:.3f} ms, p99 {:.3f} ms, "
      "max {:.3f} ms ({} live samples)",
      p50, p99, max, n);
}

void RecorderNode::closePlant(std::uint32_t plant, const Served& s) {
  const RecorderCore::FilledRows filled = core_.filledRows(plant);
  db_.set_meta(metaKey("filled_rows", plant),
               fmt::format("sensor={},command={},estimate={}", filled.sensor, filled.command,
                           filled.estimate));
  if (filled.sensor + filled.command + filled.estimate > 0)
    spdlog::warn(
        "plant {}: rows that did not arrive live and came from the trial records: "
        "sensor {}, command {}, estimate {} (the recorder fell behind the writers' "
        "history, or was down)",
        plant, filled.sensor, filled.command, filled.estimate);
  if (s.last_trial >= 0) {
    // Trials the experiment ran that have no row: lost (missed and no longer in the record
    // history). Listed in the log and in the meta row missing_trials ("" when none).
    const std::vector<std::int32_t> missing = core_.missingTrials(plant, s.last_trial);
    std::string list;
    for (std::int32_t k : missing) list += (list.empty() ? "" : ",") + std::to_string(k);
    db_.set_meta(metaKey("missing_trials", plant), list);
    if (!missing.empty())
      spdlog::error("plant {}: trials without a row in {} (lost): {}", plant, db_.path(), list);
  }
  logAttempts(plant);
}

}  // namespace flexarm::recorder
