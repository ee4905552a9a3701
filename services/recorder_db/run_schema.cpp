#include "recorder_db/run_schema.hpp"

namespace flexarm::recorder_db {

const char* const kSchemaSql = R"sql(
CREATE TABLE IF NOT EXISTS sensor (
  plant_id INTEGER NOT NULL, trial INTEGER NOT NULL, attempt INTEGER NOT NULL,
  idx INTEGER NOT NULL,
  stamp_ns INTEGER NOT NULL, theta_m REAL, arm_acc REAL, theta_a_encoder REAL,
  PRIMARY KEY (plant_id, trial, attempt, idx)) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS command (
  plant_id INTEGER NOT NULL, trial INTEGER NOT NULL, attempt INTEGER NOT NULL,
  idx INTEGER NOT NULL,
  sensor_stamp_ns INTEGER NOT NULL, u_fb REAL, u_ilc REAL, u REAL,
  PRIMARY KEY (plant_id, trial, attempt, idx)) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS estimate (
  plant_id INTEGER NOT NULL, trial INTEGER NOT NULL, attempt INTEGER NOT NULL,
  idx INTEGER NOT NULL, theta_a_hat REAL,
  PRIMARY KEY (plant_id, trial, attempt, idx)) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS ilc_input (
  plant_id INTEGER NOT NULL, iteration INTEGER NOT NULL, idx INTEGER NOT NULL, u REAL,
  PRIMARY KEY (plant_id, iteration, idx)) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS plant_trial (
  plant_id INTEGER NOT NULL, trial INTEGER NOT NULL, attempt INTEGER NOT NULL,
  outcome TEXT NOT NULL, start_ns INTEGER NOT NULL, end_ns INTEGER NOT NULL,
  missed_commands INTEGER NOT NULL, reason TEXT NOT NULL, samples INTEGER NOT NULL,
  PRIMARY KEY (plant_id, trial, attempt));
CREATE TABLE IF NOT EXISTS estimate_trial (
  plant_id INTEGER NOT NULL, trial INTEGER NOT NULL, attempt INTEGER NOT NULL,
  estimator TEXT NOT NULL, samples INTEGER NOT NULL, missing INTEGER NOT NULL,
  missing_indices TEXT NOT NULL,
  PRIMARY KEY (plant_id, trial, attempt));
CREATE TABLE IF NOT EXISTS command_trial (
  plant_id INTEGER NOT NULL, trial INTEGER NOT NULL, attempt INTEGER NOT NULL,
  samples INTEGER NOT NULL, answered INTEGER NOT NULL,
  PRIMARY KEY (plant_id, trial, attempt));
CREATE TABLE IF NOT EXISTS attempt (
  plant_id INTEGER NOT NULL, trial INTEGER NOT NULL, attempt INTEGER NOT NULL,
  status TEXT NOT NULL, reason TEXT NOT NULL,
  PRIMARY KEY (plant_id, trial, attempt));
CREATE TABLE IF NOT EXISTS trial (
  plant_id INTEGER NOT NULL, iteration INTEGER NOT NULL, attempt INTEGER NOT NULL,
  start_ns INTEGER NOT NULL, end_ns INTEGER NOT NULL, samples INTEGER NOT NULL,
  max_error_encoder REAL, max_error_estimate REAL,
  rms_error_encoder REAL, rms_error_estimate REAL, ratio REAL,
  PRIMARY KEY (plant_id, iteration));
CREATE TABLE IF NOT EXISTS status (
  stamp_ns INTEGER NOT NULL, role TEXT NOT NULL, plant_id INTEGER NOT NULL,
  ready_trial INTEGER NOT NULL, messages_in INTEGER NOT NULL,
  messages_rejected INTEGER NOT NULL, messages_out INTEGER NOT NULL,
  last_error TEXT NOT NULL, UNIQUE (stamp_ns, role, plant_id));
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT);
CREATE TABLE IF NOT EXISTS applied_input (
  plant_id INTEGER NOT NULL, trial INTEGER NOT NULL, attempt INTEGER NOT NULL,
  idx INTEGER NOT NULL, u REAL,
  PRIMARY KEY (plant_id, trial, attempt, idx)) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS trial_estimate (
  plant_id INTEGER NOT NULL, trial INTEGER NOT NULL, attempt INTEGER NOT NULL,
  idx INTEGER NOT NULL, theta_a_hat REAL,
  PRIMARY KEY (plant_id, trial, attempt, idx)) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS control (
  stamp_ns INTEGER NOT NULL, plant_id INTEGER NOT NULL, trial INTEGER NOT NULL,
  attempt INTEGER NOT NULL, command TEXT NOT NULL, samples INTEGER NOT NULL,
  purpose TEXT NOT NULL, iteration INTEGER NOT NULL,
  UNIQUE (plant_id, trial, attempt, command));
CREATE TABLE IF NOT EXISTS trial_state (
  stamp_ns INTEGER NOT NULL, plant_id INTEGER NOT NULL, trial INTEGER NOT NULL,
  attempt INTEGER NOT NULL, phase TEXT NOT NULL, idx INTEGER NOT NULL,
  UNIQUE (plant_id, trial, attempt, phase, idx));
INSERT OR IGNORE INTO meta (key, value) VALUES ('schema_version', '3');
)sql";

const std::array<const char*, kInsertCount> kInsertSql = {
    // A row filled from the plant's record (stamp_ns 0) takes the stamp of the live sample
    // that arrives after it; otherwise the first row of a key stays.
    "INSERT INTO sensor (plant_id, trial, attempt, idx, stamp_ns, theta_m, arm_acc, "
    "theta_a_encoder) VALUES (?, ?, ?, ?, ?, ?, ?, ?) ON CONFLICT (plant_id, trial, attempt, "
    "idx) DO UPDATE SET stamp_ns = excluded.stamp_ns "
    "WHERE sensor.stamp_ns = 0 AND excluded.stamp_ns <> 0",
    "INSERT OR IGNORE INTO command (plant_id, trial, attempt, idx, sensor_stamp_ns, u_fb, "
    "u_ilc, u) VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
    "INSERT OR IGNORE INTO estimate (plant_id, trial, attempt, idx, theta_a_hat) "
    "VALUES (?, ?, ?, ?, ?)",
    // The first input of an iteration stays (the learner publishes one per iteration; a
    // restarted learner publishes the same again; anything else is not the learner's).
    "INSERT OR IGNORE INTO ilc_input (plant_id, iteration, idx, u) VALUES (?, ?, ?, ?)",
    "INSERT OR IGNORE INTO plant_trial (plant_id, trial, attempt, outcome, start_ns, end_ns, "
    "missed_commands, reason, samples) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
    "INSERT OR IGNORE INTO estimate_trial (plant_id, trial, attempt, estimator, samples, "
    "missing, missing_indices) VALUES (?, ?, ?, ?, ?, ?, ?)",
    "INSERT OR IGNORE INTO command_trial (plant_id, trial, attempt, samples, answered) "
    "VALUES (?, ?, ?, ?, ?)",
    "INSERT OR REPLACE INTO attempt (plant_id, trial, attempt, status, reason) "
    "VALUES (?, ?, ?, ?, ?)",
    "INSERT OR REPLACE INTO trial (plant_id, iteration, attempt, start_ns, end_ns, samples, "
    "max_error_encoder, max_error_estimate, rms_error_encoder, rms_error_estimate, ratio) "
    "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
    "INSERT OR IGNORE INTO status (stamp_ns, role, plant_id, ready_trial, messages_in, "
    "messages_rejected, messages_out, last_error) VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
    "INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)",
    "INSERT OR IGNORE INTO applied_input (plant_id, trial, attempt, idx, u) "
    "VALUES (?, ?, ?, ?, ?)",
    "INSERT OR IGNORE INTO trial_estimate (plant_id, trial, attempt, idx, theta_a_hat) "
    "VALUES (?, ?, ?, ?, ?)",
    "INSERT OR IGNORE INTO control (stamp_ns, plant_id, trial, attempt, command, samples, "
    "purpose, iteration) VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
    "INSERT OR IGNORE INTO trial_state (stamp_ns, plant_id, trial, attempt, phase, idx) "
    "VALUES (?, ?, ?, ?, ?, ?)",
};

}  // namespace flexarm::recorder_db
