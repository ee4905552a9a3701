#pragma once
// RecorderCore: turns the decoded samples of every topic into RunDatabase rows (protocol
// step 8), without DDS.
//
// Loop samples (sensor, command, arm_estimate) are stored as they arrived; a sample is
// rejected (counted, not stored) when its plant id is not served, its trial is < 0 or beyond
// the next trial (once a RESET/START has been seen), its index is outside 0 .. N or not above
// the last index received live for that topic and trial (duplicate, out of order), or a value
// is not finite. IlcInput must have N finite values within controller.u_max and the configured
// sample time. A trial record (PlantTrial, EstimateTrial) is rejected when a series holds a
// value that is not finite, has the wrong length (a completed trial: N + 1 samples, u N; an
// aborted one: at most that; EstimateTrial N + 1 and `missing` increasing indices 0 .. N), the
// outcome is unknown, or its trial row is written already (until a TRIAL_START repeats the
// trial). Control, trial-state and status messages with an unknown enum value, a trial < 0
// (< -1 for trial state and ready_trial), RESET/START with samples != N or of a trial below
// the latest one started (stale) are rejected. PlantTrial k is stored as a summary, its vectors as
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
// The identification trial (kIdentificationTrial = -1, which flexarm-identifier drives before
// the experiment) is stored like any trial, with its own sample count
// N_id = cfg.identificationSamples() in place of N (no trial row: it has no estimate or
// reference); when the config's identification duration is not usable, trial -1 is refused.
// CommandTrial k (the controller's record of its commands; the identifier's for trial -1) is
// rejected when a series is not N long, a value is not finite, the non-zero sensor stamps do
// not increase, or it was stored already for this attempt. Its stamps must fall within the
// attempt the plant recorded, [PlantTrial.start_ns, end_ns] (in memory or in the plant_trial
// table): until that PlantTrial is in (or while the one held is of an earlier attempt than
// the record), the record is held; a record of an earlier attempt is rejected. Its commands fill the gaps of the live command table (INSERT OR IGNORE).
// A TRIAL_START k for a trial that was started before and already has data (a repeated trial)
// deletes that data and
// its trial row, so the database holds the last attempt of every trial. (START rather than
// RESET: the earlier attempt's PlantTrial precedes the plant's READY, which precedes START.)
#include <array>
#include <cstdint>
#include <initializer_list>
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
  kRepeat,      // the live sample stored last, again (a lockstep plant publishes a sample
                // again when its command did not come, and the controller answers it
                // again): not stored twice, not an error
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
  std::uint64_t repeats_live = 0;  // live samples received again (kRepeat)
  std::uint64_t backfilled = 0;   // sensor / estimate / command rows offered from the records
  std::uint64_t trial_rows = 0;   // trial rows written (including ratio rewrites)
  std::uint64_t repeats = 0;      // trials whose earlier data a TRIAL_START deleted
  std::uint64_t resumed_rows = 0;  // trial rows found in the database at start (a restart)
  std::uint64_t deferred = 0;      // trial records held until their trial was reached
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
  // `db` must outlive the core. Serves `plants`. A database that already holds trial rows
  // (a restarted recorder) is resumed: its rows count as written (ratios, highestTrialRow),
  // and samples already stored are kept. The reference is
  // sampleSCurve(cfg.reference, cfg.sample_time).angle; N = cfg.trialSamples().
  // Throws std::invalid_argument when the configuration's reference does (see s_curve.hpp).
  RecorderCore(recorder_db::RunDatabase& db, const ExperimentConfig& cfg,
               std::set<std::uint32_t> plants);

  // meta rows config_path, config, seed, started_at, domain, plus samples (N),
  // identification_samples (N_id, 0 when unusable), sample_time (T) and plant_ids. Throws what
  // RunDatabase throws.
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

  // The highest trial of `plant` whose trial row is in the database; -1 when none.
  std::int32_t highestTrialRow(std::uint32_t plant) const noexcept;
  // Trials 0 .. last of `plant` without a trial row (e.g. missed while no recorder ran and
  // no longer in the plant's record history), in increasing order.
  std::vector<std::int32_t> missingTrials(std::uint32_t plant, std::int32_t last) const;
  // Whether the commands of `plant`'s trial were filled from its CommandTrial (this attempt).
  bool hasCommandRecord(std::uint32_t plant, std::int32_t trial) const noexcept;
  // The highest iteration of `plant`'s ILC inputs stored; -1 when none.
  std::int32_t highestIlcInput(std::uint32_t plant) const noexcept;
  // Rows of `plant`'s loop tables that did not arrive live here: filled from the trial records
  // (or stored by an earlier recorder on this database). Queries the database.
  struct FilledRows {
    std::uint64_t sensor = 0, command = 0, estimate = 0;
  };
  FilledRows filledRows(std::uint32_t plant);
  // The trial rows of `plant` as last written, by iteration.
  std::vector<recorder_db::TrialRow> trialRows(std::uint32_t plant) const;

  const RecorderCounts& counts() const noexcept { return counts_; }
  int samples() const noexcept { return N_; }
  // N_id of the identification trial; 0 when the config's identification duration is unusable.
  int identificationSamples() const noexcept { return n_id_; }
  const Eigen::VectorXd& reference() const noexcept { return reference_; }

 private:
  // A restarted recorder can get the plant's record history (trial_record_writer) before
  // the controls that tell it how far the experiment is: such records of up to this many
  // trials ahead of the latest started one are held, and taken once a control (or
  // EXPERIMENT_DONE with K) reaches their trial.
  static constexpr int kMaxDeferredTrials = 64;
  static constexpr std::size_t kMaxWaitingCommandRecords = 4;
  void resumeFromDatabase();

  struct Deferred {
    std::optional<ilc::PlantTrial> plant_trial;
    std::optional<ilc::EstimateTrial> estimate_trial;
    std::optional<ilc::IlcInput> input;
    std::optional<ilc::CommandTrial> command_trial;
  };
  // Holds a record of a trial beyond the next one (within kMaxDeferredTrials); true if held.
  bool deferIfAhead(std::uint32_t plant, std::int32_t trial, Deferred record, Received& r);
  // Takes the held records whose trial has been reached, in trial order, into `r`.
  void releaseDeferred(std::uint32_t plant, Received& r);

  struct Pending {
    std::optional<ilc::PlantTrial> plant_trial;
    std::optional<ilc::EstimateTrial> estimate_trial;
  };
  struct PlantState {
    std::map<std::int32_t, Pending> pending;             // trials waiting for their pair
    std::map<std::int32_t, recorder_db::TrialRow> rows;  // trial rows in the database
    std::set<std::int32_t> with_data;  // trials with stored samples (all but ilc_input)
    std::int32_t current = -1;  // the latest trial of a RESET/START; -1 before the first
    std::int32_t highest_input = -1;  // the highest ILC input iteration stored
    std::multimap<std::int32_t, Deferred> deferred;  // records ahead of `current`, by trial
    std::set<std::int32_t> started;  // trials a TRIAL_START was received for
    // [start_ns, end_ns] of the attempt whose PlantTrial is stored, by trial
    std::map<std::int32_t, std::pair<std::uint64_t, std::uint64_t>> spans;
    // Command records waiting for their attempt's PlantTrial, by trial, oldest first (at
    // most kMaxWaitingCommandRecords each: a well-formed record of another attempt must not
    // push the real one out).
    std::map<std::int32_t, std::vector<ilc::CommandTrial>> commands_waiting;
    std::set<std::int32_t> commands_filled;  // trials whose CommandTrial was stored
    // (topic 0 sensor / 1 command / 2 arm_estimate, trial) -> what arrived live
    struct Live {
      std::int64_t highest = -1;  // the highest index stored live
      std::uint64_t stamp = 0;    // its (sensor_)stamp_ns; 0: none (arm_estimate)
      std::array<double, 3> values{};  // and its values
      std::uint64_t count = 0;    // samples stored live
    };
    std::map<std::pair<int, std::int32_t>, Live> live;
  };

  // Plant and trial checks shared by every per-trial sample; null when not accepted.
  PlantState* accept(std::uint32_t plant, std::int32_t trial, Received& r);
  Received reject(std::string field, std::string value, std::string why);
  // Rejects (into r) a trial beyond the next one once a trial has been started.
  bool futureTrialOk(const PlantState& s, std::int32_t trial, Received& r);
  // The checks of a live loop sample: index range, finite values, above the last index (the
  // last one again, with the same non-zero `stamp` and the same values, is kRepeat).
  bool liveSample(PlantState& s, int topic, std::int32_t trial, std::uint32_t index,
                  std::uint64_t stamp,
                  std::initializer_list<std::pair<const char*, double>> values, Received& r);
  bool finiteSeries(const std::vector<double>& v, const char* name, Received& r);
  bool rowNotWritten(const PlantState& s, std::int32_t trial, Received& r);
  // The stored attempt's [start_ns, end_ns] of `trial`, from memory or the plant_trial table.
  std::optional<std::pair<std::uint64_t, std::uint64_t>> spanOf(std::uint32_t plant,
                                                                PlantState& s, std::int32_t trial);
  // Stores the commands of a checked CommandTrial whose attempt spans `span`.
  Received fillCommands(PlantState& s, const ilc::CommandTrial& m,
                        std::pair<std::uint64_t, std::uint64_t> span);
  // Holds `m` until a PlantTrial of its trial comes (the oldest of a full list is dropped).
  void holdCommands(PlantState& s, const ilc::CommandTrial& m);
  // Merges the outcome of a record taken later (held, deferred) into `r`.
  static void merge(const Received& got, Received& r);
  // N of `trial`: N_id for the identification trial, N otherwise.
  int samplesOf(std::int32_t trial) const noexcept;
  Received stored(PlantState& s, std::int32_t trial);
  // Writes the trial row of `trial` if both records are held, and rewrites ratios.
  void tryTrialRow(std::uint32_t plant, PlantState& s, std::int32_t trial, Received& r);
  // Sets every row's ratio from trial 0's row (NaN without one); rewrites the changed rows.
  void refreshRatios(PlantState& s, Received& r);

  recorder_db::RunDatabase& db_;
  int N_ = 0;
  int n_id_ = 0;
  double T_ = 0.0;
  double u_max_ = 0.0;
  Eigen::VectorXd reference_;  // r(0) .. r(N)
  std::map<std::uint32_t, PlantState> plants_;
  RecorderCounts counts_;
};

}  // namespace flexarm::recorder
