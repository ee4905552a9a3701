#pragma once
// RecorderNode: RecorderCore on DDS for one plant (--plant-id) or several (--plant-ids, the
// lab of many rigs: one recorder for all), writing one SQLite file (--db); the run's trials
// are -1 .. K (--iterations K, default ilc.iterations of the config).
//
//   reads  flexarm/sensor, flexarm/command, flexarm/arm_estimate   (recorder_reader, Queue)
//          flexarm/ilc_input, flexarm/plant_trial, flexarm/estimate_trial,
//          flexarm/command_trial                              (recorder_trial_reader, Queue)
//          flexarm/trial_state                                       (control_reader, Queue)
//          flexarm/trial_control                                     (control_reader, Queue)
//          flexarm/status                                            (status_reader, Queue)
//   writes flexarm/status (ROLE_RECORDER from start-up, one per served plant; ready_trial =
//          the highest trial of that plant whose trial row is committed, -1 before)
// The DDS listeners only queue samples; run() writes them in the calling thread in batched
// transactions (committed when a trial row is written, at least once a second, and at exit).
// Each plant is sequenced on its own: on TrialControl{P, EXPERIMENT_DONE} the recorder keeps
// draining for kDrainTime for stragglers of P, and up to kDrainLimit until it holds P's last
// input U(K+1) (the input after the last trial row) and the command record of trial K's used
// attempt; when every served plant is done so, it flushes and returns 0; on SIGINT/SIGTERM it
// flushes and returns 0. Rows of the loop tables that never arrived live (the recorder fell
// behind the writers' history, or was down) and were filled from the trial records are
// counted per table, logged and written to the meta row filled_rows
// ("sensor=S,command=C,estimate=E"; plant P > 0: filled_rows.P), the trials without a row to
// missing_trials (missing_trials.P). The attempts that were not used (aborted, replaced,
// incomplete) are logged at the end; they stay in the database, see the attempt table.
// Beside the database, unless McapSettings::enabled is false (--no-mcap), the recorder writes
// every valid sample it takes from the topics above to <db stem>.mcap (run.db -> run.mcap; a
// restarted recorder, which finds that file, writes run.1.mcap, ...; mcap_recording.hpp): one
// channel per topic, log_time its reception, publish_time its source timestamp. A chunk is
// written at the end of each trial (a PlantTrial, a TrialControl STOP, ABORT or
// EXPERIMENT_DONE) and when it is full, so a recorder killed with SIGKILL loses at most what
// came after; the file is closed (summary, footer) when run() returns. An MCAP error (disk
// full) is logged once and ends the MCAP file only: run.db is written as before.
// One plant id, one rig (protocol/plant_ownership.hpp): when two participants announce the
// same plant id at once on flexarm/status, or (with --plant-ids) a plant outside the lab's
// ids announces itself, the recorder logs an error naming the id and the participants,
// commits what it holds and returns 2 (a configuration error: flexarm-run does not restart
// it and stops the run), instead of storing two rigs' data as one.
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dds/notifier.hpp"
#include "dds/participant.hpp"
#include "dds/reader.hpp"
#include "node/service_options.hpp"
#include "node/status_reporter.hpp"
#include "protocol/plant_ownership.hpp"
#include "recorder/mcap_recording.hpp"
#include "recorder/recorder_core.hpp"
#include "recorder_db/run_database.hpp"

namespace flexarm::recorder {

// The MCAP file beside the database (--no-mcap, --mcap-compression).
struct McapSettings {
  bool enabled = true;
  McapCompression compression = McapCompression::kZstd;
};

class RecorderNode {
 public:
  static constexpr std::chrono::milliseconds kDrainTime{500};
  static constexpr std::chrono::milliseconds kDrainLimit{5000};

  // Opens (or creates) the database at `db_path`, writes the meta rows and creates the DDS
  // entities. Throws std::runtime_error when the database cannot be opened or the config file
  // cannot be read again for the meta row, and what the DDS layer throws.
  // `iterations` < 0: the config's ilc.iterations. `plants` empty: options.plant_id alone.
  // `mcap`: the MCAP file beside the database; one that cannot be created is logged and the
  // recorder goes on without it.
  RecorderNode(const node::ServiceOptions& options, const std::string& db_path, int iterations = -1,
               const std::vector<std::uint32_t>& plants = {}, const McapSettings& mcap = {});

  RecorderNode(const RecorderNode&) = delete;
  RecorderNode& operator=(const RecorderNode&) = delete;

  // The loop; returns the process exit code.
  int run();

 private:
  // Drains every reader once; returns the number of samples handled.
  std::size_t drainAll();
  void handle(const Received& r, const char* topic);
  // A sample taken from `topic` into the MCAP file (nothing without one).
  template <class T>
  void record(std::string_view topic, const dds::FromWriter<T>& m);
  // Logs the MCAP file's error the first time there is one.
  void noteMcapFailure();
  using Clock = std::chrono::steady_clock;

  struct Served {
    std::unique_ptr<node::StatusReporter> reporter;  // ROLE_RECORDER for this plant
    std::int32_t last_trial = -1;                    // K of EXPERIMENT_DONE; -1 before it
    std::optional<Clock::time_point> done_at;        // when EXPERIMENT_DONE came
    bool finished = false;                           // drained after DONE (see the top)
  };

  // One line per attempt of `plant` that is not the used one of its trial.
  void logAttempts(std::uint32_t plant);
  void commit();
  // What a finished experiment of `plant` still owes the recorder (see the file comment),
  // e.g. "ILC input after trial 20, command record of trial 20"; empty when everything is in.
  std::string recordsOwed(std::uint32_t plant, const Served& s) const;
  // Marks the plants drained after their DONE as finished; true when all are.
  bool allFinished();
  // The end of a plant's recording: filled rows, missing trials (log and meta), attempts.
  void closePlant(std::uint32_t plant, const Served& s);
  // The meta row recorder_lag_ms: "p50=X,p99=Y,max=Z,samples=N" (ms) over sensor_lag_ns_.
  void writeLag();
  // "name" for plant 0, "name.P" for another: the meta key of a per-plant value.
  static std::string metaKey(const char* name, std::uint32_t plant);

  std::vector<std::uint32_t> plants_;
  std::map<std::uint32_t, Served> served_;
  protocol::PlantOwnership ownership_;
  std::string fatal_;  // a plant id conflict: the run cannot go on (run() returns 2)
  // Per live sensor sample: from its stamp (the plant's CLOCK_MONOTONIC) to this recorder
  // taking it, ns. Meaningful when the plant runs on this host; written to the meta row
  // recorder_lag_ms at the end.
  std::vector<std::uint64_t> sensor_lag_ns_;
  recorder_db::RunDatabase db_;
  RecorderCore core_;
  std::unique_ptr<McapRecording> mcap_;  // null: --no-mcap, or the file could not be created
  bool mcap_failure_logged_ = false;
  std::shared_ptr<dds::Notifier> notifier_;
  dds::DdsParticipant participant_;
  dds::Reader<ilc::SensorSample> sensor_;
  dds::Reader<ilc::ActuatorCommand> command_;
  dds::Reader<ilc::ArmAngleEstimate> estimate_;
  dds::Reader<ilc::IlcInput> ilc_input_;
  dds::Reader<ilc::PlantTrial> plant_trial_;
  dds::Reader<ilc::EstimateTrial> estimate_trial_;
  dds::Reader<ilc::CommandTrial> command_trial_;
  dds::Reader<ilc::TrialState> trial_state_;
  dds::Reader<ilc::TrialControl> control_;
  dds::Reader<ilc::ServiceStatus> status_;
  dds::Reader<ilc::PlantDiagnostics> diagnostics_;  // run.mcap only
  // Counts and rejections of messages of any plant: the first served plant's reporter.
  node::StatusReporter* reporter_ = nullptr;

  bool commit_now_ = false;  // a trial row was written since the last commit
  Clock::time_point last_commit_;
};

}  // namespace flexarm::recorder
