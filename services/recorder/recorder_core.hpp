#pragma once
// RecorderCore: turns the decoded samples of every topic into RunDatabase rows (protocol
// step 8), without DDS.
//
// Every trial-scoped message names its (plant, trial, attempt), and that is where its rows
// go: the attempt number says which attempt a sample or record belongs to, so nothing is
// held, matched by time stamps or deleted, and no attempt's rows are mixed with another's.
//   - Loop samples (sensor, command, arm_estimate) are stored as they arrive (INSERT OR
//     IGNORE on (plant, trial, attempt, idx)).
//   - The trial records fill the gaps of THEIR attempt: PlantTrial -> plant_trial, sensor
//     rows (stamp_ns 0 marks a row that did not arrive live) and applied_input;
//     EstimateTrial -> estimate_trial, trial_estimate and estimate rows; CommandTrial ->
//     command_trial and command rows (the samples a command answered). Records may come
//     before the live samples and the controls of their attempt, in any order.
//   - The attempt table says what became of every attempt: 'used' (the newest completed
//     attempt of the trial with both its PlantTrial and EstimateTrial: the trial row, every
//     metric and the learner's input come from it; for trial -1 the newest completed one),
//     'completed' (completed, not used: replaced by a later attempt, e.g. after the learner
//     refused its input), 'aborted' (its PlantTrial says so; reason: why), 'incomplete'
//     (seen, no PlantTrial yet). The trial table holds the rows of the used attempts, with
//     trial.attempt. AttemptBook (attempt_book.hpp) has the rules and the metrics.
//   - TrialControl, TrialState and ServiceStatus rows are stored once per command of an
//     attempt, per state, per status message.
// A restarted recorder resumes: the database holds rows already (RunDatabase keys them), the
// attempts and trial rows are read back, and the history the writers replay to it (records,
// controls) is stored idempotently and counted as already stored, not rejected.
//
// Rejected (counted, not stored; the rejection names topic, field, value): a message of a
// trial outside -1 .. K (K = cfg.ilc.iterations or `iterations`; trial -1 only when the
// config's identification duration is usable) or of attempt 0, anything
// protocol/record_checks.hpp refuses, an IlcInput outside 0 .. K + 1, a status of an unknown
// role or a ready_trial outside -1 .. K + 1, the controller's stale-timeout command
// (sensor_stamp_ns 0), and a live sample at or below the last index of its stream (a
// duplicate, out of order). The same live sample again (kRepeat, see recorder_checks.hpp) is
// counted, not an error. Messages of a plant not served are counted (kOtherPlant).
#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "config/experiment_config.hpp"
#include "flexarm_idl/flexarm.h"
#include "protocol/rejection.hpp"
#include "recorder/attempt_book.hpp"
#include "recorder/recorder_checks.hpp"
#include "recorder_db/run_database.hpp"

namespace flexarm::recorder {

// What became of one received message.
enum class Verdict {
  kStored,         // written to the database
  kAlreadyStored,  // the database holds it already (a history replay): counted, not an error
  kOtherPlant,     // for a plant this recorder does not serve: counted, not an error
  kRepeat,         // the live sample stored last, again: not stored twice, not an error
  kRejected,       // not stored: see `rejection`
};

struct Received {
  Verdict verdict = Verdict::kStored;
  protocol::Rejection rejection;  // kRejected: topic, field, value, why
  // Trial rows written because of this message (new rows, other attempts, new ratios), all
  // of plant `plant` (a message is of one plant).
  std::vector<std::int32_t> trial_rows;
  std::uint32_t plant = 0;
  // Worth a log line, e.g. an attempt marked aborted or replaced.
  std::vector<std::string> notes;
};

struct RecorderCounts {
  std::uint64_t stored = 0;          // messages stored
  std::uint64_t already_stored = 0;  // messages the database held already (replays)
  std::uint64_t rejected = 0;        // messages rejected
  std::uint64_t other_plant = 0;     // messages for plants not served
  std::uint64_t repeats_live = 0;    // live samples received again (kRepeat)
  std::uint64_t backfilled = 0;      // sensor / estimate / command rows offered from records
  std::uint64_t trial_rows = 0;      // trial rows written (including ratio rewrites)
  std::uint64_t attempt_rows = 0;    // attempt statuses written
  std::uint64_t resumed_rows = 0;    // trial rows found in the database at start (a restart)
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
  // `db` must outlive the core. Serves `plants`; the run's learning trials are 0 .. K with
  // K = `iterations` (>= 0), or cfg.ilc.iterations when `iterations` < 0. A database that
  // already holds rows (a restarted recorder) is resumed: its attempts, records and trial rows
  // count as written. The reference is sampleSCurve(cfg.reference, cfg.sample_time).angle;
  // N = cfg.trialSamples(). Throws std::invalid_argument when the configuration's reference
  // does (see s_curve.hpp) or K < 0; what RunDatabase throws.
  RecorderCore(recorder_db::RunDatabase& db, const ExperimentConfig& cfg,
               std::set<std::uint32_t> plants, int iterations = -1);
  RecorderCore(const RecorderCore&) = delete;  // its books read the database through it
  RecorderCore& operator=(const RecorderCore&) = delete;

  // meta rows config_path, config, seed, started_at, domain, plus samples (N),
  // identification_samples (N_id, 0 when unusable), sample_time (T), iterations (K) and
  // plant_ids. Throws what RunDatabase throws.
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
  Received onCommandTrial(const ilc::CommandTrial& c);
  Received onTrialControl(const ilc::TrialControl& c, std::uint64_t received_ns);
  Received onTrialState(const ilc::TrialState& s, std::uint64_t received_ns);
  // Stored for every plant id (the supervisor and tools want all of them).
  Received onStatus(const ilc::ServiceStatus& s);

  // The highest trial of `plant` with a trial row; -1 when none.
  std::int32_t highestTrialRow(std::uint32_t plant) const noexcept;
  // Trials 0 .. last of `plant` without a trial row (e.g. missed while no recorder ran and
  // no longer in the writers' record history), in increasing order.
  std::vector<std::int32_t> missingTrials(std::uint32_t plant, std::int32_t last) const;
  // Whether the used attempt of `plant`'s trial has its CommandTrial stored.
  bool hasCommandRecord(std::uint32_t plant, std::int32_t trial) const noexcept;
  // The highest iteration of `plant`'s ILC inputs stored; -1 when none.
  std::int32_t highestIlcInput(std::uint32_t plant) const noexcept;
  // Rows of `plant`'s loop tables that did not arrive live here: filled from the trial
  // records (or stored by an earlier recorder on this database). Queries the database.
  struct FilledRows {
    std::uint64_t sensor = 0, command = 0, estimate = 0;
  };
  FilledRows filledRows(std::uint32_t plant);
  // The trial rows of `plant` as last written, by iteration.
  std::vector<recorder_db::TrialRow> trialRows(std::uint32_t plant) const;
  // The attempts of `plant`; nullptr for a plant not served.
  const AttemptBook* book(std::uint32_t plant) const noexcept;

  const RecorderCounts& counts() const noexcept { return counts_; }
  int samples() const noexcept { return static_cast<int>(bounds_.samples); }
  // N_id of the identification trial; 0 when the config's identification duration is unusable.
  int identificationSamples() const noexcept {
    return static_cast<int>(bounds_.identification_samples);
  }
  // The last trial: K, or 2K with adjoint trials (TrialBounds::iterations).
  int iterations() const noexcept { return bounds_.iterations; }
  int learningIterations() const noexcept { return learning_iterations_; }
  const Eigen::VectorXd& reference() const noexcept { return reference_; }

 private:
  struct PlantState {
    AttemptBook book;
    std::int32_t highest_input = -1;  // the highest ILC input iteration stored
  };

  // The plant's state, or null (counted, r.verdict kOtherPlant) when it is not served.
  PlantState* served(std::uint32_t plant, Received& r);
  Received reject(protocol::Rejection why);
  Received stored(Received r, bool written);
  // Writes what the book says, into r (trial rows, notes).
  void apply(AttemptBook::Changes changes, Received& r);
  // A live sample: ordering (LiveOrder), then the row, then the attempt known.
  template <typename Row>
  Received live(PlantState& s, LiveOrder::Topic topic, const protocol::AttemptId& id,
                std::uint32_t index, std::uint64_t stamp, const std::array<double, 3>& values,
                const Row& row);
  std::vector<double> storedSeries(std::uint32_t plant, const protocol::AttemptId& id,
                                   AttemptBook::Series which);

  recorder_db::RunDatabase& db_;
  TrialBounds bounds_;
  int learning_iterations_ = 0;  // K
  double T_ = 0.0;
  double u_max_ = 0.0;  // the feed-forward limit of IlcInput (controller.ilc_max, or u_max)
  const char* u_max_key_ = "controller.u_max";
  Eigen::VectorXd reference_;  // r(0) .. r(N)
  std::map<std::uint32_t, PlantState> plants_;
  LiveOrder live_;
  RecorderCounts counts_;
};

}  // namespace flexarm::recorder
