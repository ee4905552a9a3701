#include "recorder/recorder_node.hpp"

#include <spdlog/spdlog.h>

#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "dds/topics.hpp"

namespace flexarm::recorder {
namespace {

using Clock = std::chrono::steady_clock;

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

}  // namespace

RecorderNode::RecorderNode(const node::ServiceOptions& options, const std::string& db_path,
                           int iterations)
    : plant_(options.plant_id),
      db_(openDatabase(db_path)),
      core_(db_, options.config, {options.plant_id}, iterations),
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
      reporter_(participant_, ilc::ROLE_RECORDER, plant_) {
  RunMeta meta;
  meta.config_path = options.config_path;
  meta.config_text = readFile(options.config_path);
  meta.seed = options.config.simulator.seed;
  meta.started_at = utcNow();
  meta.domain = options.domain_id;
  core_.writeMeta(meta);
  db_.flush();
  last_commit_ = Clock::now();
  spdlog::info("recording plant {} to {} (trials -1 .. K = {}, N = {}, domain {})", plant_,
               db_path, core_.iterations(), core_.samples(), options.domain_id);
  if (core_.counts().resumed_rows > 0) {
    spdlog::warn("{} already holds {} trial rows (up to trial {}): a restarted recorder "
                 "resumes; trials missed meanwhile are back-filled from the trial records, "
                 "history replayed to it is counted as already stored",
                 db_path, core_.counts().resumed_rows, core_.highestTrialRow(plant_));
    reporter_.setReadyTrial(core_.highestTrialRow(plant_));
  }
  reporter_.publish();  // ready_trial: the highest trial row (-1: up, no trial row yet)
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
      reporter_.reject(r.rejection.topic.empty() ? topic : r.rejection.topic, r.rejection.field,
                       r.rejection.value, r.rejection.why);
      return;
  }
  for (const std::string& note : r.notes) spdlog::info("{}", note);
  if (r.trial_rows.empty()) return;
  commit_now_ = true;
  for (const recorder_db::TrialRow& row : core_.trialRows(plant_)) {
    for (std::int32_t k : r.trial_rows) {
      if (row.iteration != k) continue;
      spdlog::info("trial {} row (attempt {}): max|e| {:.4e} rad (encoder), {:.4e} rad "
                   "(estimate); rms {:.4e} / {:.4e}; ratio {}",
                   k, row.attempt, row.max_error_encoder, row.max_error_estimate,
                   row.rms_error_encoder, row.rms_error_estimate,
                   std::isnan(row.ratio) ? std::string("unknown (no trial 0 yet)")
                                         : fmt::format("{:.4f}", row.ratio));
    }
  }
}

void RecorderNode::logAttempts() {
  for (const recorder_db::AttemptRow& a : db_.attempt_rows(plant_)) {
    if (a.status == "used") continue;
    spdlog::info("trial {} attempt {}: {}{} (its rows stay in the database)", a.trial, a.attempt,
                 a.status, a.reason.empty() ? std::string() : " (" + a.reason + ")");
  }
}

std::size_t RecorderNode::drainAll(bool& done) {
  std::size_t n = 0;
  // Trial-level records first, then control, then the loop samples (any order would do: every
  // message names its attempt).
  for (const auto& m : ilc_input_.drain()) {
    handle(core_.onIlcInput(m), "ilc_input");
    ++n;
  }
  for (const auto& m : plant_trial_.drain()) {
    handle(core_.onPlantTrial(m), "plant_trial");
    ++n;
  }
  for (const auto& m : estimate_trial_.drain()) {
    handle(core_.onEstimateTrial(m), "estimate_trial");
    ++n;
  }
  for (const auto& m : command_trial_.drain()) {
    handle(core_.onCommandTrial(m), "command_trial");
    ++n;
  }
  for (const auto& m : control_.drain()) {
    handle(core_.onTrialControl(m, node::monotonicNs()), "trial_control");
    if (m.plant_id() == plant_ && m.command() == ilc::EXPERIMENT_DONE) {
      done = true;
      last_trial_ = m.trial();
    }
    ++n;
  }
  for (const auto& m : trial_state_.drain()) {
    handle(core_.onTrialState(m, node::monotonicNs()), "trial_state");
    ++n;
  }
  for (const auto& m : sensor_.drain()) {
    handle(core_.onSensor(m), "sensor");
    ++n;
  }
  for (const auto& m : command_.drain()) {
    handle(core_.onCommand(m), "command");
    ++n;
  }
  for (const auto& m : estimate_.drain()) {
    handle(core_.onArmEstimate(m), "arm_estimate");
    ++n;
  }
  for (const auto& m : status_.drain()) {
    handle(core_.onStatus(m), "status");
    ++n;
  }
  reporter_.countIn(n);
  return n;
}

std::string RecorderNode::recordsOwed() const {
  std::string owed;
  if (last_trial_ >= 0 && core_.highestIlcInput(plant_) <= core_.highestTrialRow(plant_))
    owed = fmt::format("ILC input after trial {}", core_.highestTrialRow(plant_));
  if (!core_.hasCommandRecord(plant_, last_trial_))
    owed += fmt::format("{}command record of trial {}", owed.empty() ? "" : ", ", last_trial_);
  return owed;
}

void RecorderNode::commit() {
  db_.flush();
  commit_now_ = false;
  last_commit_ = Clock::now();
  const std::int32_t highest = core_.highestTrialRow(plant_);
  if (highest != reporter_.readyTrial()) reporter_.setReadyTrial(highest);
}

int RecorderNode::run() {
  bool done = false;
  std::optional<Clock::time_point> done_at;
  for (;;) {
    const std::uint64_t seen = notifier_->generation();
    drainAll(done);
    if (done && !done_at) {
      spdlog::info("EXPERIMENT_DONE: draining for {} ms", kDrainTime.count());
      done_at = Clock::now();
    }
    if (commit_now_ || (db_.pending() > 0 && Clock::now() - last_commit_ >= std::chrono::seconds(1))) {
      commit();
    }
    reporter_.tick();
    if (node::stopRequested()) break;
    if (done_at) {
      const auto waited = Clock::now() - *done_at;
      const std::string owed = recordsOwed();
      if (waited >= kDrainLimit || (waited >= kDrainTime && owed.empty())) {
        if (!owed.empty())
          spdlog::warn("EXPERIMENT_DONE: within {} ms came no {}", kDrainLimit.count(), owed);
        break;
      }
    }
    notifier_->wait_for_change(seen, std::chrono::milliseconds(50));
  }
  drainAll(done);
  const RecorderCore::FilledRows filled = core_.filledRows(plant_);
  db_.set_meta("filled_rows", fmt::format("sensor={},command={},estimate={}", filled.sensor,
                                          filled.command, filled.estimate));
  if (filled.sensor + filled.command + filled.estimate > 0)
    spdlog::warn("rows that did not arrive live and came from the trial records: sensor {}, "
                 "command {}, estimate {} (the recorder fell behind the writers' history, or "
                 "was down)",
                 filled.sensor, filled.command, filled.estimate);
  if (last_trial_ >= 0) {
    // Trials the experiment ran that have no row: lost (missed and no longer in the record
    // history). Listed in the log and in the meta row missing_trials ("" when none).
    const std::vector<std::int32_t> missing = core_.missingTrials(plant_, last_trial_);
    std::string list;
    for (std::int32_t k : missing) list += (list.empty() ? "" : ",") + std::to_string(k);
    db_.set_meta("missing_trials", list);
    if (!missing.empty())
      spdlog::error("trials without a row in {} (lost): {}", db_.path(), list);
  }
  commit();
  logAttempts();
  const RecorderCounts& c = core_.counts();
  spdlog::info("recorder for plant {} stops: {} messages stored, {} already stored (replays), "
               "{} rejected, {} for other plants, {} live samples received again, {} rows "
               "offered from trial records, {} trial row writes, {} attempt status writes; last "
               "trial row {}",
               plant_, c.stored, c.already_stored, c.rejected, c.other_plant, c.repeats_live,
               c.backfilled, c.trial_rows, c.attempt_rows, core_.highestTrialRow(plant_));
  if (!db_.integrity_ok()) {
    spdlog::error("{}: integrity check failed", db_.path());
    return 1;
  }
  return 0;
}

}  // namespace flexarm::recorder
