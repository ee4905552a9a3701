#pragma once
// The result of a run as users see it: the trial table read back from the run's database,
// printed as a table and written as summary.json.
//
// summary.json: {"completed", "iterations", "clock", "domain_id", "elapsed_s", "config",
//   "database", "restarts", "final_ratio", "trials": [{"iteration", "max_error_encoder",
//   "max_error_estimate", "rms_error_encoder", "rms_error_estimate", "ratio"}, ...]}
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace flexarm::run {

struct TrialSummary {
  int iteration = 0;
  double max_error_encoder = 0.0;
  double max_error_estimate = 0.0;
  double rms_error_encoder = 0.0;
  double rms_error_estimate = 0.0;
  double ratio = 0.0;
};

struct RunSummary {
  bool completed = false;
  int iterations = 0;
  std::string clock;
  int domain_id = 0;
  double elapsed_s = 0.0;
  std::string config;
  std::string database;
  int restarts = 0;
  std::vector<TrialSummary> trials;  ///< by iteration
};

/// Reads the `trial` table of a run database (read-only). Throws std::runtime_error naming
/// the file and SQLite's message when it cannot be opened or queried.
RunSummary readRunSummary(const std::string& db_path, unsigned plant_id);

/// iteration · max|e| (arm encoder) · max|e| (estimate) · rms · ratio to trial 0.
std::string formatTrialTable(const RunSummary& s);

nlohmann::json toJson(const RunSummary& s);

}  // namespace flexarm::run
