#pragma once
// RecorderCore: turns the decoded samples of every topic into RunDatabase rows (protocol
// step 8), without DDS.
//
// Loop samples (sensor, command, arm_estimate) are stored as they arrived (a NaN becomes
// NULL); a sample is rejected (counted, not stored) when its plant id is not served, its trial
// is < 0 or its index is outside 0 .. N. PlantTrial k is stored as a summary, its vectors as
// the applied input and as sensor rows that fill the gaps the best-effort stream left (INSERT
// OR IGNORE keeps the live rows; a back-filled row has stamp_ns 0). EstimateTrial k is stored
// as a summary and the whole-record estimate (trial_estimate), which also fills the gaps of
// the live estimate table (INSERT OR IGNORE). When the core holds PlantTrial k (COMPLETED) and
// EstimateTrial k it writes the trial row:
//   e(t) = r(t) - y(t), t = 1 .. N, r = sampleSCurve(cfg.reference, T).angle
//   max_error_* = max_t |e(t)|,  rms_error_* = sqrt(1/N sum_t e(t)^2)   (trialErrors of
//   common/ilc/trial_metrics.hpp, as the supervisor computes them; NaN, stored NULL, when a
//   series is not N + 1 finite values)
//   (y = theta_a_encoder for *_encoder, theta_a_hat for *_estimate)
//   ratio = max_error_encoder / max_error_encoder of trial 0 (NaN, stored NULL, until trial 0
//           is known; rows written earlier are rewritten when it arrives).
// A TRIAL_START k for a trial that already has data (a repeated trial) deletes that data and
// its trial row, so the database holds the last attempt of every trial. (START rather than
// RESET: the earlier attempt's PlantTrial precedes the plant's READY, which precedes START.)
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "config/experiment_config.hpp"
#include "flexarm_idl/flexarm.h"
#include "recorder_db/run_database.hpp"

namespace flexarm::recorder {

// What became of one received sample.
enum class Verdict {
  kStored,      // written to the database
  kOtherPlant,  // for a plant this recorder does not serve: counted, not an error
  kRejected,    // malformed: not stored (see field / value / why)
};

struct Received {
  Verdict verdict = Verdict::kStored;
  std::string field;  // kRejected: e.g. "index", "trial", "theta_m.size"
  std::string value;
  std::string why;
  // Trial rows written because of this sample (the new row, and rows whose ratio changed).
  std::vector<std::int32_t> trial_rows;
  // kStored: something worth a log line, e.g. a trial's earlier data deleted for a repeat.
  std::string note;
};

struct RecorderCounts {
  std::uint64_t stored = 0;       // samples stored
  std::uint64_t rejected = 0;     // samples rejected as malformed
  std::uint64_t other_plant = 0;  // samples for plants not served
  std::uint64_t backfilled = 0;   // sensor / estimate rows offered from the trial records
  std::uint64_t trial_rows = 0;   // trial rows written (including ratio rewrites)
  std::uint64_t repeats = 0;      // trials whose earlier data a TRIAL_START deleted
};

// The meta rows of a run.
struct RunMeta {
  std::string config_path;
  std::string config_text;  // the YAML as read
  std::uint64_t seed = 0;   // cfg.simulator.seed
  std::string started_at;   // ISO 8601 UTC wall-clock time the recorder started
  int domain = 0;           // DDS domain id
};

class RecorderCore {
 public:
  // `db` must outlive the core. Serves `plants`. The reference is
  // sampleSCurve(cfg.reference, cfg.sample_time).angle; N = cfg.trialSamples().
  // Throws std::invalid_argument when the configuration's reference does (see s_curve.hpp).
  RecorderCore(recorder_db::RunDatabase& db, const ExperimentConfig& cfg,
               std::set<std::uint32_t> plants);

  // meta rows config_path, config, seed, started_at, domain, plus samples (N),
  // sample_time (T) and plant_ids. Throws what RunDatabase throws.
  void writeMeta(const RunMeta& meta);

  // One per topic. `received_ns`: the recorder's CLOCK_MONOTONIC time of receipt (the
  // control and trial_state tables store it). Throw only what RunDatabase throws
  // (std::runtime_error on a SQLite failure).
  Received onSensor(const ilc::SensorSample& s);
  Received onCommand(const ilc::ActuatorCommand& c);
  Received onArmEstimate(const ilc::ArmAngleEstimate& e);
  Received onIlcInput(const ilc::IlcInput& in);
  Received onPlantTrial(const ilc::PlantTrial& t);
  Received onEstimateTrial(const ilc::EstimateTrial& e);
  Received onTrialControl(const ilc::TrialControl& c, std::uint64_t received_ns);
  Received onTrialState(const ilc::TrialState& s, std::uint64_t received_ns);
  // Stored for every plant id (the supervisor and tools want all of them).
  Received onStatus(const ilc::ServiceStatus& s);

  // The highest trial of `plant` whose trial row is in the database; -1 when none.
  std::int32_t highestTrialRow(std::uint32_t plant) const noexcept;
  // The trial rows of `plant` as last written, by iteration.
  std::vector<recorder_db::TrialRow> trialRows(std::uint32_t plant) const;

  const RecorderCounts& counts() const noexcept { return counts_; }
  int samples() const noexcept { return N_; }
  const Eigen::VectorXd& reference() const noexcept { return reference_; }

 private:
  struct Pending {
    std::optional<ilc::PlantTrial> plant_trial;
    std::optional<ilc::EstimateTrial> estimate_trial;
  };
  struct PlantState {
    std::map<std::int32_t, Pending> pending;             // trials waiting for their pair
    std::map<std::int32_t, recorder_db::TrialRow> rows;  // trial rows in the database
    std::set<std::int32_t> with_data;  // trials with stored samples (all but ilc_input)
  };

  // Plant and trial checks shared by every per-trial sample; null when not accepted.
  PlantState* accept(std::uint32_t plant, std::int32_t trial, Received& r);
  Received reject(std::string field, std::string value, std::string why);
  Received stored(PlantState& s, std::int32_t trial);
  // Writes the trial row of `trial` if both records are held, and rewrites ratios.
  void tryTrialRow(std::uint32_t plant, PlantState& s, std::int32_t trial, Received& r);
  // Sets every row's ratio from trial 0's row (NaN without one); rewrites the changed rows.
  void refreshRatios(PlantState& s, Received& r);

  recorder_db::RunDatabase& db_;
  int N_ = 0;
  double T_ = 0.0;
  Eigen::VectorXd reference_;  // r(0) .. r(N)
  std::map<std::uint32_t, PlantState> plants_;
  RecorderCounts counts_;
};

}  // namespace flexarm::recorder
