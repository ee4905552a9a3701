#include "recorder_db/run_database.hpp"

#include <array>
#include <stdexcept>
#include <utility>

#include "recorder_db/run_schema.hpp"
#include "recorder_db/sqlite_statement.hpp"

namespace flexarm::recorder_db {

namespace {

// The tables count() knows, and whether their trial column is `iteration`.
struct CountedTable {
  std::string_view name;
  bool per_iteration;
  bool has_attempt;
};
constexpr std::array<CountedTable, 11> kCounted = {{
    {"sensor", false, true},        {"command", false, true},
    {"estimate", false, true},      {"ilc_input", true, false},
    {"plant_trial", false, true},   {"trial", true, true},
    {"applied_input", false, true}, {"trial_estimate", false, true},
    {"estimate_trial", false, true}, {"command_trial", false, true},
    {"attempt", false, true},
}};

// Rows of the used attempt: the condition on (plant_id, trial, attempt).
constexpr const char* kUsed =
    " AND attempt = (SELECT attempt FROM attempt a WHERE a.plant_id = ? AND a.trial = ? AND "
    "a.status = 'used')";

}  // namespace

struct RunDatabase::Impl {
  std::string path;
  std::size_t batch_rows;
  sqlite3* db = nullptr;
  bool in_transaction = false;
  std::size_t pending = 0;
  std::array<std::unique_ptr<Statement>, kInsertCount> insert;

  Impl(std::string p, std::size_t rows) : path(std::move(p)), batch_rows(rows) {}
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  ~Impl() {
    for (auto& s : insert) s.reset();  // statements before the connection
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

  std::string text(const char* sql) {
    Statement s(db, path, sql);
    std::string v;
    while (s.next()) v = s.text(0);
    return v;
  }

  // Binds the values to insert statement `which`, runs it in the open batch; true when a row
  // was written.
  template <typename... Args>
  bool write(Insert which, const Args&... args) {
    if (!in_transaction) {
      exec("BEGIN", "begin transaction");
      in_transaction = true;
    }
    const int changed = insert[which]->bindAll(args...).run();
    if (++pending >= batch_rows) commit();
    return changed > 0;
  }

  void commit() {
    if (in_transaction) {
      exec("COMMIT", "commit");
      in_transaction = false;
      pending = 0;
    }
  }

  // Every row of `sql` with `keys` bound, each made by `make(statement)`.
  template <typename Row, typename Make, typename... Keys>
  std::vector<Row> select(const char* sql, Make make, const Keys&... keys) {
    Statement s(db, path, sql);
    s.bindAll(keys...);
    std::vector<Row> rows;
    while (s.next()) rows.push_back(make(s));
    return rows;
  }

  // Rows of a per-sample table (`columns`: "SELECT ... FROM table") of one attempt, or of
  // the trial's used attempt, by idx.
  template <typename Row, typename Make>
  std::vector<Row> perSample(const char* columns, Make make, std::uint32_t plant_id,
                             std::int32_t trial, std::optional<std::uint32_t> attempt) {
    std::string sql = std::string(columns) + " WHERE plant_id = ? AND trial = ?";
    if (attempt) {
      sql += " AND attempt = ? ORDER BY idx";
      return select<Row>(sql.c_str(), make, plant_id, trial, *attempt);
    }
    sql += std::string(kUsed) + " ORDER BY idx";
    return select<Row>(sql.c_str(), make, plant_id, trial, plant_id, trial);
  }
};

RunDatabase::RunDatabase(const std::string& path, std::size_t batch_rows)
    : impl_(std::make_unique<Impl>(path, batch_rows)) {
  if (batch_rows == 0) {
    throw std::invalid_argument("RunDatabase '" + path + "': batch_rows must be at least 1");
  }
  const int rc = sqlite3_open_v2(path.c_str(), &impl_->db,
                                 SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr);
  if (rc != SQLITE_OK) fail(path, "cannot open or create the file", impl_->db);
  sqlite3_extended_result_codes(impl_->db, 1);
  // A tool reading the file while we commit makes us wait briefly instead of failing.
  sqlite3_busy_timeout(impl_->db, 5000);
  const std::string mode = impl_->text("PRAGMA journal_mode=WAL");
  if (mode != "wal") {
    throw std::runtime_error("sqlite '" + path + "': cannot enable WAL (journal_mode is '" + mode +
                             "')");
  }
  impl_->exec("PRAGMA synchronous=NORMAL", "PRAGMA synchronous=NORMAL");
  if (!impl_->text("SELECT name FROM sqlite_master WHERE type = 'table' AND name = 'meta'")
           .empty()) {
    const std::string version =
        impl_->text("SELECT value FROM meta WHERE key = 'schema_version'");
    if (!version.empty() && version != kSchemaVersion) {
      throw std::runtime_error("sqlite '" + path + "': schema_version " + version +
                               ", this recorder writes schema_version " + kSchemaVersion +
                               " (rows keyed by attempt): record into a new file");
    }
  }
  impl_->exec(kSchemaSql, "create schema");
  for (std::size_t i = 0; i < kInsertCount; ++i)
    impl_->insert[i] = std::make_unique<Statement>(impl_->db, impl_->path, kInsertSql[i]);
}

RunDatabase::~RunDatabase() {
  if (impl_ == nullptr) return;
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

bool RunDatabase::insert(const SensorRow& r) {
  return impl_->write(kSensor, r.plant_id, r.trial, r.attempt, r.idx, r.stamp_ns, r.theta_m,
                      r.arm_acc, r.theta_a_encoder);
}
bool RunDatabase::insert(const CommandRow& r) {
  return impl_->write(kCommand, r.plant_id, r.trial, r.attempt, r.idx, r.sensor_stamp_ns, r.u_fb,
                      r.u_ilc, r.u);
}
bool RunDatabase::insert(const EstimateRow& r) {
  return impl_->write(kEstimate, r.plant_id, r.trial, r.attempt, r.idx, r.theta_a_hat);
}
bool RunDatabase::insert(const IlcInputRow& r) {
  return impl_->write(kIlcInput, r.plant_id, r.iteration, r.idx, r.u);
}
bool RunDatabase::insert(const PlantTrialRow& r) {
  return impl_->write(kPlantTrial, r.plant_id, r.trial, r.attempt, r.outcome, r.start_ns,
                      r.end_ns, r.missed_commands, r.reason, r.samples);
}
bool RunDatabase::insert(const EstimateTrialRow& r) {
  return impl_->write(kEstimateTrial, r.plant_id, r.trial, r.attempt, r.estimator, r.samples,
                      r.missing, r.missing_indices);
}
bool RunDatabase::insert(const CommandTrialRow& r) {
  return impl_->write(kCommandTrial, r.plant_id, r.trial, r.attempt, r.samples, r.answered);
}
bool RunDatabase::insert(const AttemptRow& r) {
  return impl_->write(kAttempt, r.plant_id, r.trial, r.attempt, r.status, r.reason);
}
bool RunDatabase::insert(const TrialRow& r) {
  return impl_->write(kTrial, r.plant_id, r.iteration, r.attempt, r.start_ns, r.end_ns, r.samples,
                      r.max_error_encoder, r.max_error_estimate, r.rms_error_encoder,
                      r.rms_error_estimate, r.ratio);
}
bool RunDatabase::insert(const StatusRow& r) {
  return impl_->write(kStatus, r.stamp_ns, r.role, r.plant_id, r.ready_trial, r.messages_in,
                      r.messages_rejected, r.messages_out, r.last_error);
}
bool RunDatabase::insert(const AppliedInputRow& r) {
  return impl_->write(kAppliedInput, r.plant_id, r.trial, r.attempt, r.idx, r.u);
}
bool RunDatabase::insert(const TrialEstimateRow& r) {
  return impl_->write(kTrialEstimate, r.plant_id, r.trial, r.attempt, r.idx, r.theta_a_hat);
}
bool RunDatabase::insert(const ControlRow& r) {
  return impl_->write(kControl, r.stamp_ns, r.plant_id, r.trial, r.attempt, r.command, r.samples,
                      r.purpose, r.iteration);
}
bool RunDatabase::insert(const TrialStateRow& r) {
  return impl_->write(kTrialState, r.stamp_ns, r.plant_id, r.trial, r.attempt, r.phase, r.idx);
}
void RunDatabase::set_meta(std::string_view key, std::string_view value) {
  impl_->write(kMeta, key, value);
}

void RunDatabase::flush() { impl_->commit(); }

std::size_t RunDatabase::pending() const noexcept { return impl_->pending; }

namespace {

const CountedTable& countedTable(std::string_view table) {
  for (const CountedTable& t : kCounted)
    if (t.name == table) return t;
  throw std::invalid_argument("RunDatabase::count: no per-trial table '" + std::string(table) +
                              "'");
}

}  // namespace

std::int64_t RunDatabase::count(std::string_view table, std::uint32_t plant_id,
                                std::int32_t trial) {
  const CountedTable& t = countedTable(table);
  const std::string sql = "SELECT COUNT(*) FROM " + std::string(t.name) + " WHERE plant_id = ? AND " +
                          (t.per_iteration ? "iteration" : "trial") + " = ?";
  const auto n = impl_->select<std::int64_t>(
      sql.c_str(), [](const Statement& s) { return s.int64(0); }, plant_id, trial);
  return n.empty() ? 0 : n.front();
}

std::int64_t RunDatabase::count(std::string_view table, std::uint32_t plant_id,
                                std::int32_t trial, std::uint32_t attempt) {
  const CountedTable& t = countedTable(table);
  if (!t.has_attempt) {
    throw std::invalid_argument("RunDatabase::count: table '" + std::string(table) +
                                "' has no attempt column");
  }
  const std::string sql = "SELECT COUNT(*) FROM " + std::string(t.name) + " WHERE plant_id = ? AND " +
                          (t.per_iteration ? "iteration" : "trial") + " = ? AND attempt = ?";
  const auto n = impl_->select<std::int64_t>(
      sql.c_str(), [](const Statement& s) { return s.int64(0); }, plant_id, trial, attempt);
  return n.empty() ? 0 : n.front();
}

std::optional<std::uint32_t> RunDatabase::used_attempt(std::uint32_t plant_id,
                                                       std::int32_t trial) {
  const auto a = impl_->select<std::uint32_t>(
      "SELECT attempt FROM attempt WHERE plant_id = ? AND trial = ? AND status = 'used'",
      [](const Statement& s) { return s.u32(0); }, plant_id, trial);
  if (a.empty()) return std::nullopt;
  return a.front();
}

namespace {
const auto makeSensor = [](const Statement& s) {
  return SensorRow{s.u32(0), s.i32(1), s.u32(2), s.u32(3),
                   s.u64(4), s.real(5), s.real(6), s.real(7)};
};
const auto makeCommand = [](const Statement& s) {
  return CommandRow{s.u32(0), s.i32(1), s.u32(2), s.u32(3),
                    s.u64(4), s.real(5), s.real(6), s.real(7)};
};
const auto makeEstimate = [](const Statement& s) {
  return EstimateRow{s.u32(0), s.i32(1), s.u32(2), s.u32(3), s.real(4)};
};
const auto makeApplied = [](const Statement& s) {
  return AppliedInputRow{s.u32(0), s.i32(1), s.u32(2), s.u32(3), s.real(4)};
};
const auto makeTrialEstimate = [](const Statement& s) {
  return TrialEstimateRow{s.u32(0), s.i32(1), s.u32(2), s.u32(3), s.real(4)};
};
constexpr const char* kSensorColumns =
    "SELECT plant_id, trial, attempt, idx, stamp_ns, theta_m, arm_acc, theta_a_encoder "
    "FROM sensor";
constexpr const char* kCommandColumns =
    "SELECT plant_id, trial, attempt, idx, sensor_stamp_ns, u_fb, u_ilc, u FROM command";
constexpr const char* kEstimateColumns =
    "SELECT plant_id, trial, attempt, idx, theta_a_hat FROM estimate";
constexpr const char* kAppliedColumns =
    "SELECT plant_id, trial, attempt, idx, u FROM applied_input";
constexpr const char* kTrialEstimateColumns =
    "SELECT plant_id, trial, attempt, idx, theta_a_hat FROM trial_estimate";
}  // namespace

std::vector<SensorRow> RunDatabase::sensor_rows(std::uint32_t plant_id, std::int32_t trial,
                                                std::uint32_t attempt) {
  return impl_->perSample<SensorRow>(kSensorColumns, makeSensor, plant_id, trial, attempt);
}
std::vector<SensorRow> RunDatabase::sensor_rows(std::uint32_t plant_id, std::int32_t trial) {
  return impl_->perSample<SensorRow>(kSensorColumns, makeSensor, plant_id, trial, std::nullopt);
}
std::vector<CommandRow> RunDatabase::command_rows(std::uint32_t plant_id, std::int32_t trial,
                                                  std::uint32_t attempt) {
  return impl_->perSample<CommandRow>(kCommandColumns, makeCommand, plant_id, trial, attempt);
}
std::vector<CommandRow> RunDatabase::command_rows(std::uint32_t plant_id, std::int32_t trial) {
  return impl_->perSample<CommandRow>(kCommandColumns, makeCommand, plant_id, trial,
                                      std::nullopt);
}
std::vector<EstimateRow> RunDatabase::estimate_rows(std::uint32_t plant_id, std::int32_t trial,
                                                    std::uint32_t attempt) {
  return impl_->perSample<EstimateRow>(kEstimateColumns, makeEstimate, plant_id, trial, attempt);
}
std::vector<EstimateRow> RunDatabase::estimate_rows(std::uint32_t plant_id, std::int32_t trial) {
  return impl_->perSample<EstimateRow>(kEstimateColumns, makeEstimate, plant_id, trial,
                                       std::nullopt);
}
std::vector<AppliedInputRow> RunDatabase::applied_input_rows(std::uint32_t plant_id,
                                                             std::int32_t trial,
                                                             std::uint32_t attempt) {
  return impl_->perSample<AppliedInputRow>(kAppliedColumns, makeApplied, plant_id, trial,
                                           attempt);
}
std::vector<AppliedInputRow> RunDatabase::applied_input_rows(std::uint32_t plant_id,
                                                             std::int32_t trial) {
  return impl_->perSample<AppliedInputRow>(kAppliedColumns, makeApplied, plant_id, trial,
                                           std::nullopt);
}
std::vector<TrialEstimateRow> RunDatabase::trial_estimate_rows(std::uint32_t plant_id,
                                                               std::int32_t trial,
                                                               std::uint32_t attempt) {
  return impl_->perSample<TrialEstimateRow>(kTrialEstimateColumns, makeTrialEstimate, plant_id,
                                            trial, attempt);
}
std::vector<TrialEstimateRow> RunDatabase::trial_estimate_rows(std::uint32_t plant_id,
                                                               std::int32_t trial) {
  return impl_->perSample<TrialEstimateRow>(kTrialEstimateColumns, makeTrialEstimate, plant_id,
                                            trial, std::nullopt);
}

std::vector<IlcInputRow> RunDatabase::ilc_input_rows(std::uint32_t plant_id,
                                                     std::int32_t iteration) {
  return impl_->select<IlcInputRow>(
      "SELECT plant_id, iteration, idx, u FROM ilc_input WHERE plant_id = ? AND iteration = ? "
      "ORDER BY idx",
      [](const Statement& s) { return IlcInputRow{s.u32(0), s.i32(1), s.u32(2), s.real(3)}; },
      plant_id, iteration);
}

std::vector<PlantTrialRow> RunDatabase::plant_trial_rows(std::uint32_t plant_id) {
  return impl_->select<PlantTrialRow>(
      "SELECT plant_id, trial, attempt, outcome, start_ns, end_ns, missed_commands, reason, "
      "samples FROM plant_trial WHERE plant_id = ? ORDER BY trial, attempt",
      [](const Statement& s) {
        return PlantTrialRow{s.u32(0), s.i32(1), s.u32(2),  s.text(3), s.u64(4),
                             s.u64(5), s.u32(6), s.text(7), s.u32(8)};
      },
      plant_id);
}

std::vector<EstimateTrialRow> RunDatabase::estimate_trial_rows(std::uint32_t plant_id) {
  return impl_->select<EstimateTrialRow>(
      "SELECT plant_id, trial, attempt, estimator, samples, missing, missing_indices "
      "FROM estimate_trial WHERE plant_id = ? ORDER BY trial, attempt",
      [](const Statement& s) {
        return EstimateTrialRow{s.u32(0), s.i32(1), s.u32(2), s.text(3),
                                s.u32(4), s.u32(5), s.text(6)};
      },
      plant_id);
}

std::vector<CommandTrialRow> RunDatabase::command_trial_rows(std::uint32_t plant_id) {
  return impl_->select<CommandTrialRow>(
      "SELECT plant_id, trial, attempt, samples, answered FROM command_trial "
      "WHERE plant_id = ? ORDER BY trial, attempt",
      [](const Statement& s) {
        return CommandTrialRow{s.u32(0), s.i32(1), s.u32(2), s.u32(3), s.u32(4)};
      },
      plant_id);
}

std::vector<AttemptRow> RunDatabase::attempt_rows(std::uint32_t plant_id) {
  return impl_->select<AttemptRow>(
      "SELECT plant_id, trial, attempt, status, reason FROM attempt WHERE plant_id = ? "
      "ORDER BY trial, attempt",
      [](const Statement& s) {
        return AttemptRow{s.u32(0), s.i32(1), s.u32(2), s.text(3), s.text(4)};
      },
      plant_id);
}

std::vector<TrialRow> RunDatabase::trial_rows(std::uint32_t plant_id) {
  return impl_->select<TrialRow>(
      "SELECT plant_id, iteration, attempt, start_ns, end_ns, samples, max_error_encoder, "
      "max_error_estimate, rms_error_encoder, rms_error_estimate, ratio "
      "FROM trial WHERE plant_id = ? ORDER BY iteration",
      [](const Statement& s) {
        return TrialRow{s.u32(0),  s.i32(1),  s.u32(2),  s.u64(3),  s.u64(4), s.u32(5),
                        s.real(6), s.real(7), s.real(8), s.real(9), s.real(10)};
      },
      plant_id);
}

std::vector<StatusRow> RunDatabase::status_rows() {
  return impl_->select<StatusRow>(
      "SELECT stamp_ns, role, plant_id, ready_trial, messages_in, messages_rejected, "
      "messages_out, last_error FROM status ORDER BY rowid",
      [](const Statement& s) {
        return StatusRow{s.u64(0), s.text(1), s.u32(2), s.i32(3),
                         s.u64(4), s.u64(5),  s.u64(6), s.text(7)};
      });
}

std::vector<ControlRow> RunDatabase::control_rows() {
  return impl_->select<ControlRow>(
      "SELECT stamp_ns, plant_id, trial, attempt, command, samples, purpose, iteration FROM "
      "control ORDER BY rowid",
      [](const Statement& s) {
        return ControlRow{s.u64(0),  s.u32(1), s.i32(2),  s.u32(3),
                          s.text(4), s.u32(5), s.text(6), s.i32(7)};
      });
}

std::vector<TrialStateRow> RunDatabase::trial_state_rows() {
  return impl_->select<TrialStateRow>(
      "SELECT stamp_ns, plant_id, trial, attempt, phase, idx FROM trial_state ORDER BY rowid",
      [](const Statement& s) {
        return TrialStateRow{s.u64(0), s.u32(1), s.i32(2), s.u32(3), s.text(4), s.u32(5)};
      });
}

std::optional<std::string> RunDatabase::meta(std::string_view key) {
  const auto v = impl_->select<std::string>(
      "SELECT value FROM meta WHERE key = ?", [](const Statement& s) { return s.text(0); }, key);
  if (v.empty()) return std::nullopt;
  return v.front();
}

bool RunDatabase::integrity_ok() { return impl_->text("PRAGMA integrity_check") == "ok"; }

std::string RunDatabase::journal_mode() { return impl_->text("PRAGMA journal_mode"); }

const std::string& RunDatabase::path() const noexcept { return impl_->path; }

}  // namespace flexarm::recorder_db
