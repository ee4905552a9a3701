// RunDatabase: the recorder's SQLite file for one run (one experiment).
//
// One file, WAL journal (readers such as tools/ may query it while the recorder writes),
// synchronous=NORMAL (a power cut may lose the last commits, never corrupt the file),
// prepared statements and batched transactions: rows are collected in an open transaction
// that is committed every `batch_rows` rows, on flush() and on destruction.
//
// Every trial-scoped row carries the attempt it belongs to (TrialControl.attempt: 1 for the
// first attempt at a trial, + 1 per repeat; the plant stamps every sample and record of the
// attempt with it). Nothing of one attempt is mixed with, replaced by or deleted for another:
// an aborted attempt stays, marked as such in `attempt`.
//
// Tables (primary keys in brackets; row structs in run_rows.hpp; times CLOCK_MONOTONIC ns):
//   sensor         [plant_id, trial, attempt, idx]  stamp_ns, theta_m, arm_acc, theta_a_encoder
//   command        [plant_id, trial, attempt, idx]  sensor_stamp_ns, u_fb, u_ilc, u
//   estimate       [plant_id, trial, attempt, idx]  theta_a_hat
//   applied_input  [plant_id, trial, attempt, idx]  u (PlantTrial.u: what the actuator applied)
//   trial_estimate [plant_id, trial, attempt, idx]  theta_a_hat (EstimateTrial: the
//                                                   whole-record estimate)
//   plant_trial    [plant_id, trial, attempt]  outcome, start_ns, end_ns, missed_commands,
//                                              reason, samples
//   estimate_trial [plant_id, trial, attempt]  estimator, samples, missing, missing_indices
//   command_trial  [plant_id, trial, attempt]  samples, answered (the CommandTrial's summary)
//   attempt        [plant_id, trial, attempt]  status, reason: what became of every attempt
//   trial          [plant_id, iteration]       attempt, start_ns, end_ns, samples,
//                                              max/rms errors, ratio
//   ilc_input      [plant_id, iteration, idx]  u (IlcInput carries no attempt)
//   control        (unique plant_id, trial, attempt, command)  stamp_ns, ..., samples,
//                                              purpose ('learning' or 'adjoint'), iteration
//                                              (the learning iteration the trial belongs to:
//                                              TrialControl.purpose and .iteration)
//   trial_state    (unique plant_id, trial, attempt, phase, idx)  stamp_ns, ...
//   status         (unique stamp_ns, role, plant_id)  ready_trial, counters, last_error
//   meta           [key]  value; schema_version is "3" (3: control has purpose and iteration)
//
// attempt.status is one of
//   'used'        the completed attempt whose PlantTrial and EstimateTrial the trial row, every
//                 metric and the learner used: the newest completed attempt of the trial that
//                 has both records (the identification trial -1, which has no estimate and no
//                 trial row: the newest completed attempt)
//   'completed'   completed, but not the used one (a later completed attempt replaced it, e.g.
//                 the learner refused its input and the trial was repeated; or its
//                 EstimateTrial has not arrived)
//   'aborted'     its PlantTrial says aborted (reason: why)
//   'incomplete'  samples, controls or other records seen, no PlantTrial (yet): e.g. the
//                 plant was killed mid-trial
// and reason is the PlantTrial's reason ('' when none). trial.attempt is the used attempt.
// A reader selects the used attempts' rows with
//   (plant_id, trial, attempt) IN (SELECT plant_id, trial, attempt FROM attempt
//                                  WHERE status = 'used')
// or joins on trial.attempt.
//
// Writes (insert() returns whether a row was written):
//   sensor: INSERT; a row filled from the PlantTrial (stamp_ns 0) takes the stamp of the live
//     sample that arrives after it, otherwise the first row of a key stays.
//   command, estimate, applied_input, trial_estimate, plant_trial, estimate_trial,
//     command_trial, control, trial_state, status: INSERT OR IGNORE: the first row of a key
//     (a record of an attempt, a command, a state, a status message) stays; the same again
//     (a history replay after a restart) writes nothing.
//   ilc_input: INSERT OR IGNORE: the first input of an iteration stays (the learner publishes
//     one per iteration, a restarted learner the same again).
//   attempt, trial, meta: INSERT OR REPLACE (a status, a trial row, a ratio is rewritten).
// A NaN double is stored as NULL and read back as NaN. In control and trial_state, stamp_ns
// is the recorder's receipt time (the messages carry none) of the first such message.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "recorder_db/run_rows.hpp"

namespace flexarm::recorder_db {

// RAII owner of one SQLite connection. Non-copyable, movable. Not thread-safe: use it from
// one thread (the recorder's writer thread).
//
// Every function that talks to SQLite throws std::runtime_error with the file name, the
// statement or step that failed and sqlite3_errmsg().
class RunDatabase {
 public:
  static constexpr std::size_t kDefaultBatchRows = 4096;
  static constexpr const char* kSchemaVersion = "3";

  // Opens `path`, creating the file and the schema if needed, in WAL mode. `batch_rows` >= 1:
  // rows per committed transaction. Throws std::runtime_error naming `path` if the file
  // cannot be opened or created, WAL cannot be enabled, the schema cannot be created, or the
  // file holds another schema_version (a run recorded before rows carried the attempt);
  // std::invalid_argument if batch_rows is 0.
  explicit RunDatabase(const std::string& path, std::size_t batch_rows = kDefaultBatchRows);

  // Commits pending rows and closes. Errors are swallowed (call flush() to see them).
  ~RunDatabase();

  RunDatabase(RunDatabase&&) noexcept;
  RunDatabase& operator=(RunDatabase&&) noexcept;
  RunDatabase(const RunDatabase&) = delete;
  RunDatabase& operator=(const RunDatabase&) = delete;

  // Each adds one row to the open batch (starting one if needed) and commits the batch when
  // it reaches batch_rows statements. Returns true when the row was written (see the file
  // comment for which rows a key keeps).
  bool insert(const SensorRow& row);
  bool insert(const CommandRow& row);
  bool insert(const EstimateRow& row);
  bool insert(const IlcInputRow& row);
  bool insert(const PlantTrialRow& row);
  bool insert(const EstimateTrialRow& row);
  bool insert(const CommandTrialRow& row);
  bool insert(const AttemptRow& row);
  bool insert(const TrialRow& row);
  bool insert(const StatusRow& row);
  bool insert(const AppliedInputRow& row);
  bool insert(const TrialEstimateRow& row);
  bool insert(const ControlRow& row);
  bool insert(const TrialStateRow& row);
  void set_meta(std::string_view key, std::string_view value);

  // Commits the open batch, if any.
  void flush();

  // Statements run since the last commit.
  std::size_t pending() const noexcept;

  // Read-back (sees rows not yet committed, as they are on this connection).
  //
  // Rows of `table` for one plant and trial, of every attempt (iteration for ilc_input and
  // trial). `table` is one of sensor, command, estimate, ilc_input, plant_trial, trial,
  // applied_input, trial_estimate, estimate_trial, command_trial, attempt;
  // std::invalid_argument otherwise.
  std::int64_t count(std::string_view table, std::uint32_t plant_id, std::int32_t trial);
  // The same for one attempt; every table above but ilc_input (std::invalid_argument).
  std::int64_t count(std::string_view table, std::uint32_t plant_id, std::int32_t trial,
                     std::uint32_t attempt);

  // The attempt of the trial whose status is 'used'; nullopt when none is.
  std::optional<std::uint32_t> used_attempt(std::uint32_t plant_id, std::int32_t trial);

  // Per-sample rows of one attempt, by idx; without `attempt`, of the used attempt (empty
  // when the trial has none).
  std::vector<SensorRow> sensor_rows(std::uint32_t plant_id, std::int32_t trial,
                                     std::uint32_t attempt);
  std::vector<SensorRow> sensor_rows(std::uint32_t plant_id, std::int32_t trial);
  std::vector<CommandRow> command_rows(std::uint32_t plant_id, std::int32_t trial,
                                       std::uint32_t attempt);
  std::vector<CommandRow> command_rows(std::uint32_t plant_id, std::int32_t trial);
  std::vector<EstimateRow> estimate_rows(std::uint32_t plant_id, std::int32_t trial,
                                         std::uint32_t attempt);
  std::vector<EstimateRow> estimate_rows(std::uint32_t plant_id, std::int32_t trial);
  std::vector<AppliedInputRow> applied_input_rows(std::uint32_t plant_id, std::int32_t trial,
                                                  std::uint32_t attempt);
  std::vector<AppliedInputRow> applied_input_rows(std::uint32_t plant_id, std::int32_t trial);
  std::vector<TrialEstimateRow> trial_estimate_rows(std::uint32_t plant_id, std::int32_t trial,
                                                    std::uint32_t attempt);
  std::vector<TrialEstimateRow> trial_estimate_rows(std::uint32_t plant_id, std::int32_t trial);
  std::vector<IlcInputRow> ilc_input_rows(std::uint32_t plant_id, std::int32_t iteration);

  // Per-attempt rows of a plant, by trial and attempt.
  std::vector<PlantTrialRow> plant_trial_rows(std::uint32_t plant_id);
  std::vector<EstimateTrialRow> estimate_trial_rows(std::uint32_t plant_id);
  std::vector<CommandTrialRow> command_trial_rows(std::uint32_t plant_id);
  std::vector<AttemptRow> attempt_rows(std::uint32_t plant_id);
  std::vector<TrialRow> trial_rows(std::uint32_t plant_id);  // by iteration

  std::vector<StatusRow> status_rows();         // in insertion order
  std::vector<ControlRow> control_rows();       // in insertion order
  std::vector<TrialStateRow> trial_state_rows();  // in insertion order
  std::optional<std::string> meta(std::string_view key);

  // PRAGMA integrity_check returns "ok".
  bool integrity_ok();
  // PRAGMA journal_mode, e.g. "wal".
  std::string journal_mode();

  const std::string& path() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace flexarm::recorder_db
