// RunDatabase: the recorder's SQLite file for one run (one experiment).
//
// One file, WAL journal (readers such as tools/ may query it while the recorder writes),
// synchronous=NORMAL (a power cut may lose the last commits, never corrupt the file),
// prepared statements and batched transactions: rows are collected in an open transaction
// that is committed every `batch_rows` rows, on flush() and on destruction.
//
// Tables (primary keys in brackets; all times are CLOCK_MONOTONIC nanoseconds of the plant):
//   sensor     [plant_id, trial, idx]      stamp_ns, theta_m, arm_acc, theta_a_encoder
//   command    [plant_id, trial, idx]      sensor_stamp_ns, u_fb, u_ilc, u
//   estimate   [plant_id, trial, idx]      theta_a_hat
//   ilc_input  [plant_id, iteration, idx]  u
//   plant_trial [plant_id, trial]          outcome, start_ns, end_ns, missed_commands, reason,
//                                          samples
//   trial      [plant_id, iteration]       start_ns, end_ns, samples, max/rms errors, ratio
//   status     (no key, one row per ServiceStatus received)
//   meta       [key]                       value
//   applied_input  [plant_id, trial, idx]  u (PlantTrial.u: what the actuator applied)
//   trial_estimate [plant_id, trial, idx]  theta_a_hat (EstimateTrial: the whole-record
//                                          estimate)
//   estimate_trial [plant_id, trial]       estimator, samples, missing, missing_indices
//   control    (no key, one row per TrialControl) stamp_ns, plant_id, trial, command, samples
//   trial_state (no key, one row per TrialState)  stamp_ns, plant_id, trial, phase, idx
// sensor, command, estimate and ilc_input use INSERT OR IGNORE: a sample delivered twice
// keeps its first row. plant_trial, trial, meta, applied_input, trial_estimate and
// estimate_trial use INSERT OR REPLACE: the newest record of a trial wins. A NaN double is
// stored as NULL and read back as NaN. In control and trial_state, stamp_ns is the
// recorder's receipt time (the messages carry none).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace flexarm::recorder_db {

struct SensorRow {
  std::uint32_t plant_id = 0;
  std::int32_t trial = 0;
  std::uint32_t idx = 0;
  std::uint64_t stamp_ns = 0;
  double theta_m = 0.0;
  double arm_acc = 0.0;
  double theta_a_encoder = 0.0;
  bool operator==(const SensorRow& other) const;
};

struct CommandRow {
  std::uint32_t plant_id = 0;
  std::int32_t trial = 0;
  std::uint32_t idx = 0;
  std::uint64_t sensor_stamp_ns = 0;
  double u_fb = 0.0;
  double u_ilc = 0.0;
  double u = 0.0;
  bool operator==(const CommandRow& other) const;
};

struct EstimateRow {
  std::uint32_t plant_id = 0;
  std::int32_t trial = 0;
  std::uint32_t idx = 0;
  double theta_a_hat = 0.0;
  bool operator==(const EstimateRow& other) const;
};

struct IlcInputRow {
  std::uint32_t plant_id = 0;
  std::int32_t iteration = 0;
  std::uint32_t idx = 0;
  double u = 0.0;
  bool operator==(const IlcInputRow& other) const;
};

struct PlantTrialRow {
  std::uint32_t plant_id = 0;
  std::int32_t trial = 0;
  std::string outcome;  // "completed" or "aborted"
  std::uint64_t start_ns = 0;
  std::uint64_t end_ns = 0;
  std::uint32_t missed_commands = 0;
  std::string reason;
  std::uint32_t samples = 0;
  bool operator==(const PlantTrialRow& other) const;
};

struct TrialRow {
  std::uint32_t plant_id = 0;
  std::int32_t iteration = 0;
  std::uint64_t start_ns = 0;
  std::uint64_t end_ns = 0;
  std::uint32_t samples = 0;
  double max_error_encoder = 0.0;
  double max_error_estimate = 0.0;
  double rms_error_encoder = 0.0;
  double rms_error_estimate = 0.0;
  double ratio = 0.0;  // e.g. error of this iteration over the first; NaN when undefined
  bool operator==(const TrialRow& other) const;  // NaN equals NaN here
};

struct StatusRow {
  std::uint64_t stamp_ns = 0;
  std::string role;  // "plant", "estimator", ...
  std::uint32_t plant_id = 0;
  std::int32_t ready_trial = -1;
  std::uint64_t messages_in = 0;
  std::uint64_t messages_rejected = 0;
  std::uint64_t messages_out = 0;
  std::string last_error;
  bool operator==(const StatusRow& other) const;
};

struct AppliedInputRow {
  std::uint32_t plant_id = 0;
  std::int32_t trial = 0;
  std::uint32_t idx = 0;
  double u = 0.0;
  bool operator==(const AppliedInputRow& other) const;
};

struct TrialEstimateRow {
  std::uint32_t plant_id = 0;
  std::int32_t trial = 0;
  std::uint32_t idx = 0;
  double theta_a_hat = 0.0;
  bool operator==(const TrialEstimateRow& other) const;
};

struct EstimateTrialRow {
  std::uint32_t plant_id = 0;
  std::int32_t trial = 0;
  std::string estimator;        // "accelerometer", "kalman", "model" or "encoder"
  std::uint32_t samples = 0;    // length of theta_a_hat
  std::uint32_t missing = 0;    // samples the estimator never received live
  std::string missing_indices;  // those indices, comma-separated ("" when none)
  bool operator==(const EstimateTrialRow& other) const;
};

struct ControlRow {
  std::uint64_t stamp_ns = 0;
  std::uint32_t plant_id = 0;
  std::int32_t trial = 0;
  std::string command;  // "start", "stop", "abort", "reset", "experiment_done"
  std::uint32_t samples = 0;
  bool operator==(const ControlRow& other) const;
};

struct TrialStateRow {
  std::uint64_t stamp_ns = 0;
  std::uint32_t plant_id = 0;
  std::int32_t trial = 0;
  std::string phase;  // "idle", "resetting", "ready", "running", "completed", "aborted"
  std::uint32_t idx = 0;
  bool operator==(const TrialStateRow& other) const;
};

// RAII owner of one SQLite connection. Non-copyable, movable. Not thread-safe: use it from
// one thread (the recorder's writer thread).
//
// Every function that talks to SQLite throws std::runtime_error with the file name, the
// statement or step that failed and sqlite3_errmsg().
class RunDatabase {
 public:
  static constexpr std::size_t kDefaultBatchRows = 4096;

  // Opens `path`, creating the file and the schema if needed, in WAL mode. `batch_rows` >= 1:
  // rows per committed transaction. Throws std::runtime_error naming `path` if the file
  // cannot be opened or created, WAL cannot be enabled, or the schema cannot be created;
  // std::invalid_argument if batch_rows is 0.
  explicit RunDatabase(const std::string& path, std::size_t batch_rows = kDefaultBatchRows);

  // Commits pending rows and closes. Errors are swallowed (call flush() to see them).
  ~RunDatabase();

  RunDatabase(RunDatabase&&) noexcept;
  RunDatabase& operator=(RunDatabase&&) noexcept;
  RunDatabase(const RunDatabase&) = delete;
  RunDatabase& operator=(const RunDatabase&) = delete;

  // Each adds one row to the open batch (starting one if needed) and commits the batch when
  // it reaches batch_rows rows. Per-sample rows keep the first row of an index (INSERT OR
  // IGNORE), except that a sensor row with stamp_ns 0 (back-filled) takes the stamp of a
  // later row with one (the live sample).
  void insert(const SensorRow& row);
  void insert(const CommandRow& row);
  void insert(const EstimateRow& row);
  void insert(const IlcInputRow& row);
  void insert(const PlantTrialRow& row);
  void insert(const TrialRow& row);
  void insert(const StatusRow& row);
  void insert(const AppliedInputRow& row);
  void insert(const TrialEstimateRow& row);
  void insert(const EstimateTrialRow& row);
  void insert(const ControlRow& row);
  void insert(const TrialStateRow& row);
  void set_meta(std::string_view key, std::string_view value);

  // Deletes the per-sample rows of one trial (sensor, command, estimate, applied_input,
  // trial_estimate) and its trial row, as part of the open batch (counted as one row).
  // plant_trial and estimate_trial rows stay (the next record of the trial replaces them).
  void delete_trial(std::uint32_t plant_id, std::int32_t trial);

  // Commits the open batch, if any.
  void flush();

  // Rows inserted since the last commit.
  std::size_t pending() const noexcept;

  // Read-back (sees rows not yet committed, as they are on this connection).
  // Rows of `table` for one plant and trial (iteration for ilc_input and trial). `table` is
  // one of sensor, command, estimate, ilc_input, plant_trial, trial, applied_input,
  // trial_estimate, estimate_trial; std::invalid_argument otherwise.
  std::int64_t count(std::string_view table, std::uint32_t plant_id, std::int32_t trial);
  std::vector<SensorRow> sensor_rows(std::uint32_t plant_id, std::int32_t trial);    // by idx
  std::vector<CommandRow> command_rows(std::uint32_t plant_id, std::int32_t trial);  // by idx
  std::vector<EstimateRow> estimate_rows(std::uint32_t plant_id, std::int32_t trial);
  std::vector<IlcInputRow> ilc_input_rows(std::uint32_t plant_id, std::int32_t iteration);
  std::vector<PlantTrialRow> plant_trial_rows(std::uint32_t plant_id);  // by trial
  std::vector<TrialRow> trial_rows(std::uint32_t plant_id);             // by iteration
  std::vector<StatusRow> status_rows();                                 // in insertion order
  std::vector<AppliedInputRow> applied_input_rows(std::uint32_t plant_id, std::int32_t trial);
  std::vector<TrialEstimateRow> trial_estimate_rows(std::uint32_t plant_id,
                                                    std::int32_t trial);      // by idx
  std::vector<EstimateTrialRow> estimate_trial_rows(std::uint32_t plant_id);  // by trial
  std::vector<ControlRow> control_rows();                                     // in insertion order
  std::vector<TrialStateRow> trial_state_rows();                              // in insertion order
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
