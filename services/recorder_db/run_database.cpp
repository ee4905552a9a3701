#include "recorder_db/run_database.hpp"

#include <sqlite3.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace flexarm::recorder_db {

namespace {

constexpr const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS sensor (
  plant_id INTEGER NOT NULL, trial INTEGER NOT NULL, idx INTEGER NOT NULL,
  stamp_ns INTEGER NOT NULL, theta_m REAL, arm_acc REAL, theta_a_encoder REAL,
  PRIMARY KEY (plant_id, trial, idx)) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS command (
  plant_id INTEGER NOT NULL, trial INTEGER NOT NULL, idx INTEGER NOT NULL,
  sensor_stamp_ns INTEGER NOT NULL, u_fb REAL, u_ilc REAL, u REAL,
  PRIMARY KEY (plant_id, trial, idx)) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS estimate (
  plant_id INTEGER NOT NULL, trial INTEGER NOT NULL, idx INTEGER NOT NULL,
  theta_a_hat REAL,
  PRIMARY KEY (plant_id, trial, idx)) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS ilc_input (
  plant_id INTEGER NOT NULL, iteration INTEGER NOT NULL, idx INTEGER NOT NULL,
  u REAL,
  PRIMARY KEY (plant_id, iteration, idx)) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS plant_trial (
  plant_id INTEGER NOT NULL, trial INTEGER NOT NULL, outcome TEXT NOT NULL,
  start_ns INTEGER NOT NULL, end_ns INTEGER NOT NULL, missed_commands INTEGER NOT NULL,
  reason TEXT NOT NULL, samples INTEGER NOT NULL,
  PRIMARY KEY (plant_id, trial));
CREATE TABLE IF NOT EXISTS trial (
  plant_id INTEGER NOT NULL, iteration INTEGER NOT NULL,
  start_ns INTEGER NOT NULL, end_ns INTEGER NOT NULL, samples INTEGER NOT NULL,
  max_error_encoder REAL, max_error_estimate REAL,
  rms_error_encoder REAL, rms_error_estimate REAL, ratio REAL,
  PRIMARY KEY (plant_id, iteration));
CREATE TABLE IF NOT EXISTS status (
  stamp_ns INTEGER NOT NULL, role TEXT NOT NULL, plant_id INTEGER NOT NULL,
  ready_trial INTEGER NOT NULL, messages_in INTEGER NOT NULL,
  messages_rejected INTEGER NOT NULL, messages_out INTEGER NOT NULL,
  last_error TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT);
CREATE TABLE IF NOT EXISTS applied_input (
  plant_id INTEGER NOT NULL, trial INTEGER NOT NULL, idx INTEGER NOT NULL,
  u REAL,
  PRIMARY KEY (plant_id, trial, idx)) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS trial_estimate (
  plant_id INTEGER NOT NULL, trial INTEGER NOT NULL, idx INTEGER NOT NULL,
  theta_a_hat REAL,
  PRIMARY KEY (plant_id, trial, idx)) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS estimate_trial (
  plant_id INTEGER NOT NULL, trial INTEGER NOT NULL, estimator TEXT NOT NULL,
  samples INTEGER NOT NULL, missing INTEGER NOT NULL, missing_indices TEXT NOT NULL,
  PRIMARY KEY (plant_id, trial));
CREATE TABLE IF NOT EXISTS control (
  stamp_ns INTEGER NOT NULL, plant_id INTEGER NOT NULL, trial INTEGER NOT NULL,
  command TEXT NOT NULL, samples INTEGER NOT NULL);
CREATE TABLE IF NOT EXISTS trial_state (
  stamp_ns INTEGER NOT NULL, plant_id INTEGER NOT NULL, trial INTEGER NOT NULL,
  phase TEXT NOT NULL, idx INTEGER NOT NULL);
INSERT OR IGNORE INTO meta (key, value) VALUES ('schema_version', '1');
)sql";

// A row back-filled from the plant's record (stamp_ns 0) takes the stamp of the live sample
// that arrives after it; otherwise the first row of an index stays.
constexpr const char* kInsertSensor =
    "INSERT INTO sensor (plant_id, trial, idx, stamp_ns, theta_m, arm_acc, theta_a_encoder) "
    "VALUES (?, ?, ?, ?, ?, ?, ?) ON CONFLICT (plant_id, trial, idx) DO UPDATE SET "
    "stamp_ns = excluded.stamp_ns WHERE sensor.stamp_ns = 0 AND excluded.stamp_ns <> 0";
constexpr const char* kInsertCommand =
    "INSERT OR IGNORE INTO command (plant_id, trial, idx, sensor_stamp_ns, u_fb, u_ilc, u) "
    "VALUES (?, ?, ?, ?, ?, ?, ?)";
constexpr const char* kInsertEstimate =
    "INSERT OR IGNORE INTO estimate (plant_id, trial, idx, theta_a_hat) VALUES (?, ?, ?, ?)";
constexpr const char* kInsertIlcInput =
    "INSERT OR IGNORE INTO ilc_input (plant_id, iteration, idx, u) VALUES (?, ?, ?, ?)";
constexpr const char* kInsertPlantTrial =
    "INSERT OR REPLACE INTO plant_trial (plant_id, trial, outcome, start_ns, end_ns, "
    "missed_commands, reason, samples) VALUES (?, ?, ?, ?, ?, ?, ?, ?)";
constexpr const char* kInsertTrial =
    "INSERT OR REPLACE INTO trial (plant_id, iteration, start_ns, end_ns, samples, "
    "max_error_encoder, max_error_estimate, rms_error_encoder, rms_error_estimate, ratio) "
    "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)";
constexpr const char* kInsertStatus =
    "INSERT INTO status (stamp_ns, role, plant_id, ready_trial, messages_in, "
    "messages_rejected, messages_out, last_error) VALUES (?, ?, ?, ?, ?, ?, ?, ?)";
constexpr const char* kInsertMeta = "INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)";
constexpr const char* kInsertAppliedInput =
    "INSERT OR REPLACE INTO applied_input (plant_id, trial, idx, u) VALUES (?, ?, ?, ?)";
constexpr const char* kInsertTrialEstimate =
    "INSERT OR REPLACE INTO trial_estimate (plant_id, trial, idx, theta_a_hat) "
    "VALUES (?, ?, ?, ?)";
constexpr const char* kInsertEstimateTrial =
    "INSERT OR REPLACE INTO estimate_trial (plant_id, trial, estimator, samples, missing, "
    "missing_indices) VALUES (?, ?, ?, ?, ?, ?)";
constexpr const char* kInsertControl =
    "INSERT INTO control (stamp_ns, plant_id, trial, command, samples) VALUES (?, ?, ?, ?, ?)";
constexpr const char* kInsertTrialState =
    "INSERT INTO trial_state (stamp_ns, plant_id, trial, phase, idx) VALUES (?, ?, ?, ?, ?)";
// delete_trial: every per-sample table of a trial, and its trial row.
constexpr const char* kDeleteTrialTables[] = {
    "DELETE FROM sensor WHERE plant_id = ? AND trial = ?",
    "DELETE FROM command WHERE plant_id = ? AND trial = ?",
    "DELETE FROM estimate WHERE plant_id = ? AND trial = ?",
    "DELETE FROM applied_input WHERE plant_id = ? AND trial = ?",
    "DELETE FROM trial_estimate WHERE plant_id = ? AND trial = ?",
    "DELETE FROM trial WHERE plant_id = ? AND iteration = ?",
};

// NaN and +-inf compare equal to themselves; everything else exactly.
bool same(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

}  // namespace

bool SensorRow::operator==(const SensorRow& o) const {
  return plant_id == o.plant_id && trial == o.trial && idx == o.idx && stamp_ns == o.stamp_ns &&
         same(theta_m, o.theta_m) && same(arm_acc, o.arm_acc) &&
         same(theta_a_encoder, o.theta_a_encoder);
}

bool CommandRow::operator==(const CommandRow& o) const {
  return plant_id == o.plant_id && trial == o.trial && idx == o.idx &&
         sensor_stamp_ns == o.sensor_stamp_ns && same(u_fb, o.u_fb) && same(u_ilc, o.u_ilc) &&
         same(u, o.u);
}

bool EstimateRow::operator==(const EstimateRow& o) const {
  return plant_id == o.plant_id && trial == o.trial && idx == o.idx &&
         same(theta_a_hat, o.theta_a_hat);
}

bool IlcInputRow::operator==(const IlcInputRow& o) const {
  return plant_id == o.plant_id && iteration == o.iteration && idx == o.idx && same(u, o.u);
}

bool PlantTrialRow::operator==(const PlantTrialRow& o) const {
  return plant_id == o.plant_id && trial == o.trial && outcome == o.outcome &&
         start_ns == o.start_ns && end_ns == o.end_ns && missed_commands == o.missed_commands &&
         reason == o.reason && samples == o.samples;
}

bool TrialRow::operator==(const TrialRow& o) const {
  return plant_id == o.plant_id && iteration == o.iteration && start_ns == o.start_ns &&
         end_ns == o.end_ns && samples == o.samples &&
         same(max_error_encoder, o.max_error_encoder) &&
         same(max_error_estimate, o.max_error_estimate) &&
         same(rms_error_encoder, o.rms_error_encoder) &&
         same(rms_error_estimate, o.rms_error_estimate) && same(ratio, o.ratio);
}

bool StatusRow::operator==(const StatusRow& o) const {
  return stamp_ns == o.stamp_ns && role == o.role && plant_id == o.plant_id &&
         ready_trial == o.ready_trial && messages_in == o.messages_in &&
         messages_rejected == o.messages_rejected && messages_out == o.messages_out &&
         last_error == o.last_error;
}

bool AppliedInputRow::operator==(const AppliedInputRow& o) const {
  return plant_id == o.plant_id && trial == o.trial && idx == o.idx && same(u, o.u);
}

bool TrialEstimateRow::operator==(const TrialEstimateRow& o) const {
  return plant_id == o.plant_id && trial == o.trial && idx == o.idx &&
         same(theta_a_hat, o.theta_a_hat);
}

bool EstimateTrialRow::operator==(const EstimateTrialRow& o) const {
  return plant_id == o.plant_id && trial == o.trial && estimator == o.estimator &&
         samples == o.samples && missing == o.missing && missing_indices == o.missing_indices;
}

bool ControlRow::operator==(const ControlRow& o) const {
  return stamp_ns == o.stamp_ns && plant_id == o.plant_id && trial == o.trial &&
         command == o.command && samples == o.samples;
}

bool TrialStateRow::operator==(const TrialStateRow& o) const {
  return stamp_ns == o.stamp_ns && plant_id == o.plant_id && trial == o.trial && phase == o.phase &&
         idx == o.idx;
}

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what, sqlite3* db) {
  throw std::runtime_error("sqlite '" + path + "': " + what + ": " +
                           (db != nullptr ? sqlite3_errmsg(db) : "out of memory"));
}

// A prepared statement: bind by position (1-based), step, read columns, reset.
class Statement {
 public:
  Statement(sqlite3* db, const std::string& path, const char* sql)
      : db_(db), path_(&path), sql_(sql) {
    if (sqlite3_prepare_v3(db, sql, -1, SQLITE_PREPARE_PERSISTENT, &stmt_, nullptr) != SQLITE_OK) {
      fail(path, std::string("prepare \"") + sql + "\"", db);
    }
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& bind(int i, std::int64_t v) {
    check(sqlite3_bind_int64(stmt_, i, v), "bind");
    return *this;
  }
  Statement& bind(int i, double v) {
    // SQLite turns NaN into NULL anyway; say so explicitly.
    check(std::isnan(v) ? sqlite3_bind_null(stmt_, i) : sqlite3_bind_double(stmt_, i, v), "bind");
    return *this;
  }
  Statement& bind(int i, std::string_view v) {
    check(sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT),
          "bind");
    return *this;
  }

  // Runs a statement that returns no row, then resets it.
  void run() {
    const int rc = sqlite3_step(stmt_);
    sqlite3_reset(stmt_);
    if (rc != SQLITE_DONE) {
      fail(*path_, std::string("step \"") + sql_ + "\"", db_);
    }
    sqlite3_clear_bindings(stmt_);
  }

  // Advances to the next row; false at the end (the statement is then reset).
  bool next() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) {
      return true;
    }
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
    if (rc != SQLITE_DONE) {
      fail(*path_, std::string("step \"") + sql_ + "\"", db_);
    }
    return false;
  }

  std::int64_t int64(int col) const { return sqlite3_column_int64(stmt_, col); }
  double real(int col) const {
    return sqlite3_column_type(stmt_, col) == SQLITE_NULL ? std::numeric_limits<double>::quiet_NaN()
                                                          : sqlite3_column_double(stmt_, col);
  }
  std::string text(int col) const {
    const unsigned char* p = sqlite3_column_text(stmt_, col);
    return p != nullptr ? std::string(reinterpret_cast<const char*>(p),
                                      static_cast<std::size_t>(sqlite3_column_bytes(stmt_, col)))
                        : std::string();
  }

 private:
  void check(int rc, const char* what) {
    if (rc != SQLITE_OK) {
      fail(*path_, std::string(what) + " \"" + sql_ + "\"", db_);
    }
  }

  sqlite3* db_;
  const std::string* path_;
  const char* sql_;
  sqlite3_stmt* stmt_ = nullptr;
};

std::int64_t as_int(std::uint64_t v) { return static_cast<std::int64_t>(v); }

}  // namespace

struct RunDatabase::Impl {
  std::string path;
  std::size_t batch_rows;
  sqlite3* db = nullptr;
  bool in_transaction = false;
  std::size_t pending = 0;
  std::unique_ptr<Statement> insert_sensor, insert_command, insert_estimate, insert_ilc_input,
      insert_plant_trial, insert_trial, insert_status, insert_meta;
  std::unique_ptr<Statement> insert_applied_input, insert_trial_estimate, insert_estimate_trial,
      insert_control, insert_trial_state;
  std::vector<std::unique_ptr<Statement>> delete_trial;

  Impl(std::string p, std::size_t rows) : path(std::move(p)), batch_rows(rows) {}
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  ~Impl() {
    // Statements must be finalized before the connection is closed.
    insert_sensor.reset();
    insert_command.reset();
    insert_estimate.reset();
    insert_ilc_input.reset();
    insert_plant_trial.reset();
    insert_trial.reset();
    insert_status.reset();
    insert_meta.reset();
    insert_applied_input.reset();
    insert_trial_estimate.reset();
    insert_estimate_trial.reset();
    insert_control.reset();
    insert_trial_state.reset();
    delete_trial.clear();
    sqlite3_close_v2(db);
  }

  void exec(const char* sql, const char* what) {
    char* message = nullptr;
    if (sqlite3_exec(db, sql, nullptr, nullptr, &message) != SQLITE_OK) {
      const std::string text = message != nullptr ? message : sqlite3_errmsg(db);
      sqlite3_free(message);
      throw std::runtime_error("sqlite '" + path + "': " + what + ": " + text);
    }
  }

  std::string pragma_text(const char* sql) {
    Statement s(db, path, sql);
    return s.next() ? s.text(0) : std::string();
  }

  void before_insert() {
    if (!in_transaction) {
      exec("BEGIN", "begin transaction");
      in_transaction = true;
    }
  }

  void after_insert() {
    if (++pending >= batch_rows) {
      commit();
    }
  }

  void commit() {
    if (in_transaction) {
      exec("COMMIT", "commit");
      in_transaction = false;
      pending = 0;
    }
  }
};

RunDatabase::RunDatabase(const std::string& path, std::size_t batch_rows)
    : impl_(std::make_unique<Impl>(path, batch_rows)) {
  if (batch_rows == 0) {
    throw std::invalid_argument("RunDatabase '" + path + "': batch_rows must be at least 1");
  }
  const int rc = sqlite3_open_v2(path.c_str(), &impl_->db,
                                 SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr);
  if (rc != SQLITE_OK) {
    fail(path, "cannot open or create the file", impl_->db);
  }
  sqlite3_extended_result_codes(impl_->db, 1);
  // A tool reading the file while we commit makes us wait briefly instead of failing.
  sqlite3_busy_timeout(impl_->db, 5000);
  const std::string mode = impl_->pragma_text("PRAGMA journal_mode=WAL");
  if (mode != "wal") {
    throw std::runtime_error("sqlite '" + path + "': cannot enable WAL (journal_mode is '" + mode +
                             "')");
  }
  impl_->exec("PRAGMA synchronous=NORMAL", "PRAGMA synchronous=NORMAL");
  impl_->exec(kSchema, "create schema");

  impl_->insert_sensor = std::make_unique<Statement>(impl_->db, impl_->path, kInsertSensor);
  impl_->insert_command = std::make_unique<Statement>(impl_->db, impl_->path, kInsertCommand);
  impl_->insert_estimate = std::make_unique<Statement>(impl_->db, impl_->path, kInsertEstimate);
  impl_->insert_ilc_input = std::make_unique<Statement>(impl_->db, impl_->path, kInsertIlcInput);
  impl_->insert_plant_trial =
      std::make_unique<Statement>(impl_->db, impl_->path, kInsertPlantTrial);
  impl_->insert_trial = std::make_unique<Statement>(impl_->db, impl_->path, kInsertTrial);
  impl_->insert_status = std::make_unique<Statement>(impl_->db, impl_->path, kInsertStatus);
  impl_->insert_meta = std::make_unique<Statement>(impl_->db, impl_->path, kInsertMeta);
  impl_->insert_applied_input =
      std::make_unique<Statement>(impl_->db, impl_->path, kInsertAppliedInput);
  impl_->insert_trial_estimate =
      std::make_unique<Statement>(impl_->db, impl_->path, kInsertTrialEstimate);
  impl_->insert_estimate_trial =
      std::make_unique<Statement>(impl_->db, impl_->path, kInsertEstimateTrial);
  impl_->insert_control = std::make_unique<Statement>(impl_->db, impl_->path, kInsertControl);
  impl_->insert_trial_state =
      std::make_unique<Statement>(impl_->db, impl_->path, kInsertTrialState);
  for (const char* sql : kDeleteTrialTables) {
    impl_->delete_trial.push_back(std::make_unique<Statement>(impl_->db, impl_->path, sql));
  }
}

RunDatabase::~RunDatabase() {
  if (impl_ == nullptr) {
    return;
  }
  try {
    impl_->commit();
  } catch (const std::exception&) {
    // Nothing sensible to do while closing; flush() reports errors.
  }
}

RunDatabase::RunDatabase(RunDatabase&&) noexcept = default;
RunDatabase& RunDatabase::operator=(RunDatabase&& other) noexcept {
  if (this != &other) {
    if (impl_ != nullptr) {
      try {
        impl_->commit();
      } catch (const std::exception&) {
        // As in the destructor.
      }
    }
    impl_ = std::move(other.impl_);
  }
  return *this;
}

void RunDatabase::insert(const SensorRow& r) {
  impl_->before_insert();
  impl_->insert_sensor->bind(1, std::int64_t{r.plant_id})
      .bind(2, std::int64_t{r.trial})
      .bind(3, std::int64_t{r.idx})
      .bind(4, as_int(r.stamp_ns))
      .bind(5, r.theta_m)
      .bind(6, r.arm_acc)
      .bind(7, r.theta_a_encoder)
      .run();
  impl_->after_insert();
}

void RunDatabase::insert(const CommandRow& r) {
  impl_->before_insert();
  impl_->insert_command->bind(1, std::int64_t{r.plant_id})
      .bind(2, std::int64_t{r.trial})
      .bind(3, std::int64_t{r.idx})
      .bind(4, as_int(r.sensor_stamp_ns))
      .bind(5, r.u_fb)
      .bind(6, r.u_ilc)
      .bind(7, r.u)
      .run();
  impl_->after_insert();
}

void RunDatabase::insert(const EstimateRow& r) {
  impl_->before_insert();
  impl_->insert_estimate->bind(1, std::int64_t{r.plant_id})
      .bind(2, std::int64_t{r.trial})
      .bind(3, std::int64_t{r.idx})
      .bind(4, r.theta_a_hat)
      .run();
  impl_->after_insert();
}

void RunDatabase::insert(const IlcInputRow& r) {
  impl_->before_insert();
  impl_->insert_ilc_input->bind(1, std::int64_t{r.plant_id})
      .bind(2, std::int64_t{r.iteration})
      .bind(3, std::int64_t{r.idx})
      .bind(4, r.u)
      .run();
  impl_->after_insert();
}

void RunDatabase::insert(const PlantTrialRow& r) {
  impl_->before_insert();
  impl_->insert_plant_trial->bind(1, std::int64_t{r.plant_id})
      .bind(2, std::int64_t{r.trial})
      .bind(3, std::string_view(r.outcome))
      .bind(4, as_int(r.start_ns))
      .bind(5, as_int(r.end_ns))
      .bind(6, std::int64_t{r.missed_commands})
      .bind(7, std::string_view(r.reason))
      .bind(8, std::int64_t{r.samples})
      .run();
  impl_->after_insert();
}

void RunDatabase::insert(const TrialRow& r) {
  impl_->before_insert();
  impl_->insert_trial->bind(1, std::int64_t{r.plant_id})
      .bind(2, std::int64_t{r.iteration})
      .bind(3, as_int(r.start_ns))
      .bind(4, as_int(r.end_ns))
      .bind(5, std::int64_t{r.samples})
      .bind(6, r.max_error_encoder)
      .bind(7, r.max_error_estimate)
      .bind(8, r.rms_error_encoder)
      .bind(9, r.rms_error_estimate)
      .bind(10, r.ratio)
      .run();
  impl_->after_insert();
}

void RunDatabase::insert(const StatusRow& r) {
  impl_->before_insert();
  impl_->insert_status->bind(1, as_int(r.stamp_ns))
      .bind(2, std::string_view(r.role))
      .bind(3, std::int64_t{r.plant_id})
      .bind(4, std::int64_t{r.ready_trial})
      .bind(5, as_int(r.messages_in))
      .bind(6, as_int(r.messages_rejected))
      .bind(7, as_int(r.messages_out))
      .bind(8, std::string_view(r.last_error))
      .run();
  impl_->after_insert();
}

void RunDatabase::insert(const AppliedInputRow& r) {
  impl_->before_insert();
  impl_->insert_applied_input->bind(1, std::int64_t{r.plant_id})
      .bind(2, std::int64_t{r.trial})
      .bind(3, std::int64_t{r.idx})
      .bind(4, r.u)
      .run();
  impl_->after_insert();
}

void RunDatabase::insert(const TrialEstimateRow& r) {
  impl_->before_insert();
  impl_->insert_trial_estimate->bind(1, std::int64_t{r.plant_id})
      .bind(2, std::int64_t{r.trial})
      .bind(3, std::int64_t{r.idx})
      .bind(4, r.theta_a_hat)
      .run();
  impl_->after_insert();
}

void RunDatabase::insert(const EstimateTrialRow& r) {
  impl_->before_insert();
  impl_->insert_estimate_trial->bind(1, std::int64_t{r.plant_id})
      .bind(2, std::int64_t{r.trial})
      .bind(3, std::string_view(r.estimator))
      .bind(4, std::int64_t{r.samples})
      .bind(5, std::int64_t{r.missing})
      .bind(6, std::string_view(r.missing_indices))
      .run();
  impl_->after_insert();
}

void RunDatabase::insert(const ControlRow& r) {
  impl_->before_insert();
  impl_->insert_control->bind(1, as_int(r.stamp_ns))
      .bind(2, std::int64_t{r.plant_id})
      .bind(3, std::int64_t{r.trial})
      .bind(4, std::string_view(r.command))
      .bind(5, std::int64_t{r.samples})
      .run();
  impl_->after_insert();
}

void RunDatabase::insert(const TrialStateRow& r) {
  impl_->before_insert();
  impl_->insert_trial_state->bind(1, as_int(r.stamp_ns))
      .bind(2, std::int64_t{r.plant_id})
      .bind(3, std::int64_t{r.trial})
      .bind(4, std::string_view(r.phase))
      .bind(5, std::int64_t{r.idx})
      .run();
  impl_->after_insert();
}

void RunDatabase::delete_trial(std::uint32_t plant_id, std::int32_t trial) {
  impl_->before_insert();
  for (const auto& statement : impl_->delete_trial) {
    statement->bind(1, std::int64_t{plant_id}).bind(2, std::int64_t{trial}).run();
  }
  impl_->after_insert();
}

void RunDatabase::set_meta(std::string_view key, std::string_view value) {
  impl_->before_insert();
  impl_->insert_meta->bind(1, key).bind(2, value).run();
  impl_->after_insert();
}

void RunDatabase::flush() { impl_->commit(); }

std::size_t RunDatabase::pending() const noexcept { return impl_->pending; }

std::int64_t RunDatabase::count(std::string_view table, std::uint32_t plant_id,
                                std::int32_t trial) {
  const char* sql = nullptr;
  if (table == "sensor") {
    sql = "SELECT COUNT(*) FROM sensor WHERE plant_id = ? AND trial = ?";
  } else if (table == "command") {
    sql = "SELECT COUNT(*) FROM command WHERE plant_id = ? AND trial = ?";
  } else if (table == "estimate") {
    sql = "SELECT COUNT(*) FROM estimate WHERE plant_id = ? AND trial = ?";
  } else if (table == "ilc_input") {
    sql = "SELECT COUNT(*) FROM ilc_input WHERE plant_id = ? AND iteration = ?";
  } else if (table == "plant_trial") {
    sql = "SELECT COUNT(*) FROM plant_trial WHERE plant_id = ? AND trial = ?";
  } else if (table == "trial") {
    sql = "SELECT COUNT(*) FROM trial WHERE plant_id = ? AND iteration = ?";
  } else if (table == "applied_input") {
    sql = "SELECT COUNT(*) FROM applied_input WHERE plant_id = ? AND trial = ?";
  } else if (table == "trial_estimate") {
    sql = "SELECT COUNT(*) FROM trial_estimate WHERE plant_id = ? AND trial = ?";
  } else if (table == "estimate_trial") {
    sql = "SELECT COUNT(*) FROM estimate_trial WHERE plant_id = ? AND trial = ?";
  } else {
    throw std::invalid_argument("RunDatabase::count: no per-trial table '" + std::string(table) +
                                "'");
  }
  Statement s(impl_->db, impl_->path, sql);
  s.bind(1, std::int64_t{plant_id}).bind(2, std::int64_t{trial});
  std::int64_t n = 0;
  while (s.next()) {
    n = s.int64(0);
  }
  return n;
}

std::vector<SensorRow> RunDatabase::sensor_rows(std::uint32_t plant_id, std::int32_t trial) {
  Statement s(impl_->db, impl_->path,
              "SELECT plant_id, trial, idx, stamp_ns, theta_m, arm_acc, theta_a_encoder "
              "FROM sensor WHERE plant_id = ? AND trial = ? ORDER BY idx");
  s.bind(1, std::int64_t{plant_id}).bind(2, std::int64_t{trial});
  std::vector<SensorRow> rows;
  while (s.next()) {
    rows.push_back({static_cast<std::uint32_t>(s.int64(0)), static_cast<std::int32_t>(s.int64(1)),
                    static_cast<std::uint32_t>(s.int64(2)), static_cast<std::uint64_t>(s.int64(3)),
                    s.real(4), s.real(5), s.real(6)});
  }
  return rows;
}

std::vector<CommandRow> RunDatabase::command_rows(std::uint32_t plant_id, std::int32_t trial) {
  Statement s(impl_->db, impl_->path,
              "SELECT plant_id, trial, idx, sensor_stamp_ns, u_fb, u_ilc, u "
              "FROM command WHERE plant_id = ? AND trial = ? ORDER BY idx");
  s.bind(1, std::int64_t{plant_id}).bind(2, std::int64_t{trial});
  std::vector<CommandRow> rows;
  while (s.next()) {
    rows.push_back({static_cast<std::uint32_t>(s.int64(0)), static_cast<std::int32_t>(s.int64(1)),
                    static_cast<std::uint32_t>(s.int64(2)), static_cast<std::uint64_t>(s.int64(3)),
                    s.real(4), s.real(5), s.real(6)});
  }
  return rows;
}

std::vector<EstimateRow> RunDatabase::estimate_rows(std::uint32_t plant_id, std::int32_t trial) {
  Statement s(impl_->db, impl_->path,
              "SELECT plant_id, trial, idx, theta_a_hat "
              "FROM estimate WHERE plant_id = ? AND trial = ? ORDER BY idx");
  s.bind(1, std::int64_t{plant_id}).bind(2, std::int64_t{trial});
  std::vector<EstimateRow> rows;
  while (s.next()) {
    rows.push_back({static_cast<std::uint32_t>(s.int64(0)), static_cast<std::int32_t>(s.int64(1)),
                    static_cast<std::uint32_t>(s.int64(2)), s.real(3)});
  }
  return rows;
}

std::vector<IlcInputRow> RunDatabase::ilc_input_rows(std::uint32_t plant_id,
                                                     std::int32_t iteration) {
  Statement s(impl_->db, impl_->path,
              "SELECT plant_id, iteration, idx, u "
              "FROM ilc_input WHERE plant_id = ? AND iteration = ? ORDER BY idx");
  s.bind(1, std::int64_t{plant_id}).bind(2, std::int64_t{iteration});
  std::vector<IlcInputRow> rows;
  while (s.next()) {
    rows.push_back({static_cast<std::uint32_t>(s.int64(0)), static_cast<std::int32_t>(s.int64(1)),
                    static_cast<std::uint32_t>(s.int64(2)), s.real(3)});
  }
  return rows;
}

std::vector<PlantTrialRow> RunDatabase::plant_trial_rows(std::uint32_t plant_id) {
  Statement s(impl_->db, impl_->path,
              "SELECT plant_id, trial, outcome, start_ns, end_ns, missed_commands, reason, "
              "samples FROM plant_trial WHERE plant_id = ? ORDER BY trial");
  s.bind(1, std::int64_t{plant_id});
  std::vector<PlantTrialRow> rows;
  while (s.next()) {
    rows.push_back({static_cast<std::uint32_t>(s.int64(0)), static_cast<std::int32_t>(s.int64(1)),
                    s.text(2), static_cast<std::uint64_t>(s.int64(3)),
                    static_cast<std::uint64_t>(s.int64(4)), static_cast<std::uint32_t>(s.int64(5)),
                    s.text(6), static_cast<std::uint32_t>(s.int64(7))});
  }
  return rows;
}

std::vector<TrialRow> RunDatabase::trial_rows(std::uint32_t plant_id) {
  Statement s(impl_->db, impl_->path,
              "SELECT plant_id, iteration, start_ns, end_ns, samples, max_error_encoder, "
              "max_error_estimate, rms_error_encoder, rms_error_estimate, ratio "
              "FROM trial WHERE plant_id = ? ORDER BY iteration");
  s.bind(1, std::int64_t{plant_id});
  std::vector<TrialRow> rows;
  while (s.next()) {
    rows.push_back({static_cast<std::uint32_t>(s.int64(0)), static_cast<std::int32_t>(s.int64(1)),
                    static_cast<std::uint64_t>(s.int64(2)), static_cast<std::uint64_t>(s.int64(3)),
                    static_cast<std::uint32_t>(s.int64(4)), s.real(5), s.real(6), s.real(7),
                    s.real(8), s.real(9)});
  }
  return rows;
}

std::vector<StatusRow> RunDatabase::status_rows() {
  Statement s(impl_->db, impl_->path,
              "SELECT stamp_ns, role, plant_id, ready_trial, messages_in, messages_rejected, "
              "messages_out, last_error FROM status ORDER BY rowid");
  std::vector<StatusRow> rows;
  while (s.next()) {
    rows.push_back({static_cast<std::uint64_t>(s.int64(0)), s.text(1),
                    static_cast<std::uint32_t>(s.int64(2)), static_cast<std::int32_t>(s.int64(3)),
                    static_cast<std::uint64_t>(s.int64(4)), static_cast<std::uint64_t>(s.int64(5)),
                    static_cast<std::uint64_t>(s.int64(6)), s.text(7)});
  }
  return rows;
}

std::vector<AppliedInputRow> RunDatabase::applied_input_rows(std::uint32_t plant_id,
                                                             std::int32_t trial) {
  Statement s(impl_->db, impl_->path,
              "SELECT plant_id, trial, idx, u "
              "FROM applied_input WHERE plant_id = ? AND trial = ? ORDER BY idx");
  s.bind(1, std::int64_t{plant_id}).bind(2, std::int64_t{trial});
  std::vector<AppliedInputRow> rows;
  while (s.next()) {
    rows.push_back({static_cast<std::uint32_t>(s.int64(0)), static_cast<std::int32_t>(s.int64(1)),
                    static_cast<std::uint32_t>(s.int64(2)), s.real(3)});
  }
  return rows;
}

std::vector<TrialEstimateRow> RunDatabase::trial_estimate_rows(std::uint32_t plant_id,
                                                               std::int32_t trial) {
  Statement s(impl_->db, impl_->path,
              "SELECT plant_id, trial, idx, theta_a_hat "
              "FROM trial_estimate WHERE plant_id = ? AND trial = ? ORDER BY idx");
  s.bind(1, std::int64_t{plant_id}).bind(2, std::int64_t{trial});
  std::vector<TrialEstimateRow> rows;
  while (s.next()) {
    rows.push_back({static_cast<std::uint32_t>(s.int64(0)), static_cast<std::int32_t>(s.int64(1)),
                    static_cast<std::uint32_t>(s.int64(2)), s.real(3)});
  }
  return rows;
}

std::vector<EstimateTrialRow> RunDatabase::estimate_trial_rows(std::uint32_t plant_id) {
  Statement s(impl_->db, impl_->path,
              "SELECT plant_id, trial, estimator, samples, missing, missing_indices "
              "FROM estimate_trial WHERE plant_id = ? ORDER BY trial");
  s.bind(1, std::int64_t{plant_id});
  std::vector<EstimateTrialRow> rows;
  while (s.next()) {
    rows.push_back({static_cast<std::uint32_t>(s.int64(0)), static_cast<std::int32_t>(s.int64(1)),
                    s.text(2), static_cast<std::uint32_t>(s.int64(3)),
                    static_cast<std::uint32_t>(s.int64(4)), s.text(5)});
  }
  return rows;
}

std::vector<ControlRow> RunDatabase::control_rows() {
  Statement s(impl_->db, impl_->path,
              "SELECT stamp_ns, plant_id, trial, command, samples FROM control ORDER BY rowid");
  std::vector<ControlRow> rows;
  while (s.next()) {
    rows.push_back({static_cast<std::uint64_t>(s.int64(0)), static_cast<std::uint32_t>(s.int64(1)),
                    static_cast<std::int32_t>(s.int64(2)), s.text(3),
                    static_cast<std::uint32_t>(s.int64(4))});
  }
  return rows;
}

std::vector<TrialStateRow> RunDatabase::trial_state_rows() {
  Statement s(impl_->db, impl_->path,
              "SELECT stamp_ns, plant_id, trial, phase, idx FROM trial_state ORDER BY rowid");
  std::vector<TrialStateRow> rows;
  while (s.next()) {
    rows.push_back({static_cast<std::uint64_t>(s.int64(0)), static_cast<std::uint32_t>(s.int64(1)),
                    static_cast<std::int32_t>(s.int64(2)), s.text(3),
                    static_cast<std::uint32_t>(s.int64(4))});
  }
  return rows;
}

std::optional<std::string> RunDatabase::meta(std::string_view key) {
  Statement s(impl_->db, impl_->path, "SELECT value FROM meta WHERE key = ?");
  s.bind(1, key);
  std::optional<std::string> value;
  while (s.next()) {
    value = s.text(0);
  }
  return value;
}

bool RunDatabase::integrity_ok() { return impl_->pragma_text("PRAGMA integrity_check") == "ok"; }

std::string RunDatabase::journal_mode() { return impl_->pragma_text("PRAGMA journal_mode"); }

const std::string& RunDatabase::path() const noexcept { return impl_->path; }

}  // namespace flexarm::recorder_db
