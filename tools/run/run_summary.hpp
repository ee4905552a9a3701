#pragma once
// The result of a run as users see it: the trial table read back from the run's database,
// printed as a table and written as summary.json.
//
// summary.json: {"completed", "iterations", "clock", "domain_id", "elapsed_s", "config",
//   "database", "restarts", "final_ratio", "trials": [{"iteration", "trial", "purpose",
//   "attempt", "max_error_encoder", "max_error_estimate", "rms_error_encoder",
//   "rms_error_estimate", "ratio"}, ...], "adjoint_trials": [same], "trials_used",
//   "attempts": [{"plant_id", "trial", "attempt", "status", "reason"}, ...]}
// `trials` are the learning trials, one per learning iteration (trial = iteration for every
// law but model_free); `adjoint_trials` the model_free law's adjoint trials ([] otherwise);
// trials_used counts both. final_ratio is the last learning trial's.
// A trial's numbers come from its used attempt (`attempt`); `attempts` lists the attempts
// that were not used (aborted, replaced by a later one, incomplete), [] when every trial ran
// once. A run of several rigs adds "plants": [{"plant_id", "true_model", "identified_model",
// "trials", "final_ratio", "restarts", "completed"}, ...] (RigSummary); the top-level trials
// are plant 0's. flexarm-run adds what the run cost: "discovery_s" (from starting the learning
// services to the last rig's first RESET, as the recorder received it; null when a rig has
// none), "participants" (service processes started: one DDS participant each, restarts not
// counted) and "processes": [{"name", "runs", "cpu_s", "max_rss_mb"}, ...] (per process name,
// from the rusage of each exit: CPU time summed over its runs, the largest peak RSS).
#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace flexarm::run {

struct TrialSummary {
  int iteration = 0;     ///< the learning iteration (= trial for laws without adjoint trials)
  int trial = 0;         ///< the trial's number on the wire
  bool adjoint = false;  ///< an adjoint trial (model_free) of `iteration`
  unsigned attempt = 1;  ///< the used attempt the numbers come from
  double max_error_encoder = 0.0;
  double max_error_estimate = 0.0;
  double rms_error_encoder = 0.0;
  double rms_error_estimate = 0.0;
  double ratio = 0.0;
};

/// A row of the attempt table whose status is not 'used'.
struct AttemptSummary {
  unsigned plant_id = 0;
  int trial = 0;
  unsigned attempt = 1;
  std::string status;  ///< "completed", "aborted" or "incomplete"
  std::string reason;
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
  std::vector<TrialSummary> trials;          ///< the learning trials, by iteration
  std::vector<TrialSummary> adjoint_trials;  ///< the adjoint trials (model_free), by trial
  std::vector<AttemptSummary> attempts;  ///< not used, by trial and attempt
  /// When the recorder received the first RESET of trial 0 (its CLOCK_MONOTONIC, ns); 0 when
  /// it has none.
  std::int64_t first_reset_ns = 0;
};

/// Reads the `trial` table and the attempts that were not used from a run database
/// (read-only). Throws std::runtime_error naming the file and SQLite's message when it cannot
/// be opened or queried.
RunSummary readRunSummary(const std::string& db_path, unsigned plant_id);

/// iteration · max|e| (arm encoder) · max|e| (estimate) · rms · ratio to trial 0; then one
/// line per attempt that was not used.
std::string formatTrialTable(const RunSummary& s);

nlohmann::json toJson(const RunSummary& s);

/// One rig of a run of several.
struct RigSummary {
  unsigned plant_id = 0;
  RunSummary run;                   ///< readRunSummary(db, plant_id) and its completion
  nlohmann::json true_model;        ///< {Ja, k, b, f, ktau, Jm, r} of the simulated rig
  nlohmann::json identified_model;  ///< the same keys, estimated; null when not identified
  int restarts = 0;                 ///< restarts of this rig's services
};

/// {"plant_id", "true_model", "identified_model", "trials" (as toJson), "final_ratio",
/// "restarts", "completed"}.
nlohmann::json toJson(const RigSummary& r);

/// One line per rig: plant id, trials stored, max|e| (arm encoder) of the first and the last
/// trial, their ratio, the attempts not used, restarts.
std::string formatRigTable(const std::vector<RigSummary>& rigs);

}  // namespace flexarm::run
