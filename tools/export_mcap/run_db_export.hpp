#pragma once
// exportRunDbToMcap: an MCAP file from a run's run.db, for runs recorded before the recorder
// wrote run.mcap itself (run.db schema 2 and 3), or without it (--no-mcap).
//
// The file is what the recorder writes live (McapRecording, docs/mcap.md): the same schemas
// (omgidl, the text of idl/flexarm.idl), one cdr channel per topic and each message the IDL
// sample serialized by its PubSubType. The samples are rebuilt from the rows:
//   flexarm/sensor         one per sensor row (every attempt, used or not)
//   flexarm/command        one per command row
//   flexarm/arm_estimate   one per estimate row
//   flexarm/ilc_input      one per iteration of ilc_input; purpose and learning_iteration from
//                          that trial's control rows (schema 2: learning, the trial);
//                          sample_time from the run's configuration (meta config)
//   flexarm/plant_trial    one per plant_trial row; theta_m, arm_acc, theta_a_encoder from the
//                          attempt's sensor rows and u from its applied_input rows
//   flexarm/estimate_trial one per estimate_trial row; theta_a_hat from trial_estimate,
//                          missing from missing_indices
//   flexarm/command_trial  one per command_trial row; its sequences from the command rows
//   flexarm/trial_control  one per control row (schema 2: purpose learning, iteration = trial)
//   flexarm/trial_state    one per trial_state row
//   flexarm/status         one per status row (followed_trial/attempt are not in run.db: 0)
// flexarm/plant_diagnostics is not in run.db: its channel has no message.
//
// Times: run.db keeps CLOCK_MONOTONIC times (run_database.hpp), so log_time and publish_time
// are both the row's time on that clock: a sensor row's stamp_ns (a row filled from the
// PlantTrial record, stamp 0: the attempt's start_ns + idx * T), a command's sensor_stamp_ns,
// an estimate's sensor stamp, a record's end_ns (the plant's; the estimate and command
// records: their attempt's PlantTrial end_ns), a control or state row's stamp_ns (the
// recorder's receipt), a status row's stamp_ns, an IlcInput's: the first control of its trial.
// The messages are written in that time order (ties: in the order of the list above).
//
// Throws std::runtime_error naming the file and what is wrong: the database cannot be opened
// read-only, its schema_version is not 2 or 3 (the value), a column holds a value the IDL has
// no name for (table, column, value), the configuration in meta does not parse; and what
// McapRecording throws for `mcap_path` (it must not exist).
#include <cstdint>
#include <map>
#include <string>

#include "recorder/mcap_writer.hpp"

namespace flexarm::tools {

struct McapExportResult {
  int schema_version = 0;                      // of the run.db read
  std::uint64_t messages = 0;                  // written, on every channel
  std::map<std::string, std::uint64_t> topic;  // messages per topic name
  std::uint32_t chunks = 0;
};

McapExportResult exportRunDbToMcap(const std::string& db_path, const std::string& mcap_path,
                                   recorder::McapOptions options = {});

}  // namespace flexarm::tools
