#pragma once
// The rows of the run database (run_database.hpp), one struct per table, in column order.
// Times are CLOCK_MONOTONIC nanoseconds; a NaN double is stored as NULL and read back as NaN.
// operator== compares every column exactly, NaN equal to NaN.
#include <cstdint>
#include <string>

namespace flexarm::recorder_db {

struct SensorRow {
  std::uint32_t plant_id = 0;
  std::int32_t trial = 0;
  std::uint32_t attempt = 1;
  std::uint32_t idx = 0;
  std::uint64_t stamp_ns = 0;  // 0: filled from the PlantTrial (never received live)
  double theta_m = 0.0;
  double arm_acc = 0.0;
  double theta_a_encoder = 0.0;
  bool operator==(const SensorRow& other) const;
};

struct CommandRow {
  std::uint32_t plant_id = 0;
  std::int32_t trial = 0;
  std::uint32_t attempt = 1;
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
  std::uint32_t attempt = 1;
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
  std::uint32_t attempt = 1;
  std::string outcome;  // "completed" or "aborted"
  std::uint64_t start_ns = 0;
  std::uint64_t end_ns = 0;
  std::uint32_t missed_commands = 0;
  std::string reason;
  std::uint32_t samples = 0;  // length of theta_m
  bool operator==(const PlantTrialRow& other) const;
};

struct EstimateTrialRow {
  std::uint32_t plant_id = 0;
  std::int32_t trial = 0;
  std::uint32_t attempt = 1;
  std::string estimator;        // "accelerometer", "kalman", "model" or "encoder"
  std::uint32_t samples = 0;    // length of theta_a_hat
  std::uint32_t missing = 0;    // samples the estimator never received live
  std::string missing_indices;  // those indices, comma-separated ("" when none)
  bool operator==(const EstimateTrialRow& other) const;
};

struct CommandTrialRow {
  std::uint32_t plant_id = 0;
  std::int32_t trial = 0;
  std::uint32_t attempt = 1;
  std::uint32_t samples = 0;   // length of the record's series (N)
  std::uint32_t answered = 0;  // samples a command answered (non-zero sensor stamp)
  bool operator==(const CommandTrialRow& other) const;
};

struct AttemptRow {
  std::uint32_t plant_id = 0;
  std::int32_t trial = 0;
  std::uint32_t attempt = 1;
  std::string status;  // "used", "completed", "aborted" or "incomplete"
  std::string reason;  // the PlantTrial's reason; "" when none
  bool operator==(const AttemptRow& other) const;
};

struct TrialRow {
  std::uint32_t plant_id = 0;
  std::int32_t iteration = 0;
  std::uint32_t attempt = 1;  // the used attempt the numbers come from
  std::uint64_t start_ns = 0;
  std::uint64_t end_ns = 0;
  std::uint32_t samples = 0;
  double max_error_encoder = 0.0;
  double max_error_estimate = 0.0;
  double rms_error_encoder = 0.0;
  double rms_error_estimate = 0.0;
  double ratio = 0.0;  // max_error_encoder over trial 0's; NaN when undefined
  bool operator==(const TrialRow& other) const;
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
  std::uint32_t attempt = 1;
  std::uint32_t idx = 0;
  double u = 0.0;
  bool operator==(const AppliedInputRow& other) const;
};

struct TrialEstimateRow {
  std::uint32_t plant_id = 0;
  std::int32_t trial = 0;
  std::uint32_t attempt = 1;
  std::uint32_t idx = 0;
  double theta_a_hat = 0.0;
  bool operator==(const TrialEstimateRow& other) const;
};

struct ControlRow {
  std::uint64_t stamp_ns = 0;  // the recorder's receipt time
  std::uint32_t plant_id = 0;
  std::int32_t trial = 0;
  std::uint32_t attempt = 0;  // 0: a command of no attempt (e.g. experiment_done)
  std::string command;        // "start", "stop", "abort", "reset", "experiment_done"
  std::uint32_t samples = 0;
  std::string purpose = "learning";  // "learning" or "adjoint" (TrialControl.purpose)
  std::int32_t iteration = 0;        // the learning iteration of the trial
  bool operator==(const ControlRow& other) const;
};

struct TrialStateRow {
  std::uint64_t stamp_ns = 0;  // the recorder's receipt time
  std::uint32_t plant_id = 0;
  std::int32_t trial = 0;
  std::uint32_t attempt = 0;  // 0: the plant is in no attempt (idle)
  std::string phase;          // "idle", "resetting", "ready", "running", "completed", "aborted"
  std::uint32_t idx = 0;
  bool operator==(const TrialStateRow& other) const;
};

}  // namespace flexarm::recorder_db
