#pragma once
// What the end-to-end and tool tests share: running a command or flexarm-run as a child
// process (its output read line by line as it comes, so a test can act on the progress of the
// experiment), and reading the run's database. Only loopback is used (flexarm-run's default participant profile), on
// the domain id the test gives.
#include <sqlite3.h>

#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

namespace flexarm::e2e {

struct CommandResult {
  int status = -1;  ///< the command's exit status; -1 when it did not exit normally
  std::string out;  ///< stdout and stderr
};

/// Runs `cmd` with /bin/sh, stderr joined to stdout. `on_line` (optional) sees each output
/// line as it arrives.
CommandResult runCommand(const std::string& cmd,
                         const std::function<void(const std::string&)>& on_line = {});

struct RunResult {
  int status = -1;      ///< flexarm-run's exit status; -1 when it did not exit normally
  std::string output;   ///< stdout and stderr
  std::filesystem::path out;
  double seconds = 0.0;
  nlohmann::json summary;  ///< OUT/summary.json (null when absent)
};

/// flexarm-run --bin-dir BIN --root SRC --domain `domain` --out TMP/flexarm_`name` `extra`,
/// under `timeout -k 5 timeout_s`. `on_line` (optional) sees each output line as it arrives.
RunResult runFlexarm(const std::string& name, int domain, const std::string& extra,
                     int timeout_s = 240,
                     const std::function<void(const std::string&)>& on_line = {});

/// A read-only SQLite connection; failures are reported as test failures.
class Db {
 public:
  explicit Db(const std::filesystem::path& p);
  ~Db();
  Db(const Db&) = delete;
  Db& operator=(const Db&) = delete;
  /// The first column of the first row as a number (NULL: 0, as sqlite3_column_double; no
  /// row: NaN).
  double scalar(const std::string& sql);
  /// The first column of the first row as text ("" when there is none).
  std::string text(const std::string& sql);

 private:
  sqlite3* db_ = nullptr;
};

/// SQL condition on a row of a table with plant_id, trial, attempt columns (sensor, command,
/// estimate, applied_input, trial_estimate, plant_trial, estimate_trial, command_trial): the
/// row belongs to the trial's used attempt (the one its trial row and the learner used; see
/// services/recorder_db/run_database.hpp). `alias` qualifies the columns, e.g. "a" gives
/// "(a.plant_id, a.trial, a.attempt) IN (...)"; `schema` names the database whose attempt
/// table decides (e.g. "ref" for an ATTACHed one; "" the main one). Prefix " AND " or
/// " WHERE " yourself.
std::string usedAttempt(const std::string& alias = "", const std::string& schema = "");

/// The file's contents ("" when it cannot be read).
std::string readFile(const std::filesystem::path& p);

}  // namespace flexarm::e2e
