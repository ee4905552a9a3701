#pragma once
// IdentifierNode: IdentifierCore on the DDS topics, then the estimate.
//
//   reads  flexarm/status, flexarm/trial_state, flexarm/plant_trial, flexarm/sensor
//   writes flexarm/trial_control (RESET/START of trial -1), flexarm/command, flexarm/status
//          (ROLE_IDENTIFIER), flexarm/command_trial (the trial's commands, CommandLog, once
//          the plant's record of the completed trial is in)
//
// When the identification trial is complete it estimates the model from the record
// (identification_report.hpp: identify()), prints the report to stdout and writes the files
// asked for: the model as a config section (--model-out), the results as JSON (--json-out),
// the record as CSV (--csv-out, the format tools/lab identify reads). It sends
// EXPERIMENT_DONE only when asked (--experiment-done): by default the plant and the recorder
// stay up for the learning trials that follow. Exit status 0 when the model was estimated,
// 1 otherwise (130 when interrupted).
#include <memory>
#include <string>

#include "dds/notifier.hpp"
#include "dds/participant.hpp"
#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "flexarm_idl/flexarm.h"
#include "identifier/identifier_core.hpp"
#include "node/command_log.hpp"
#include "node/service_options.hpp"
#include "node/status_reporter.hpp"

namespace CLI {
class App;
}

namespace flexarm::identifier {

struct IdentifierOptions {
  std::string model_out;  ///< empty: not written
  std::string json_out;
  std::string csv_out;
  bool wait_for_recorder = true;
  bool experiment_done = false;
  int max_repeats = 2;
};

void addIdentifierOptions(CLI::App& app, IdentifierOptions& options);

class IdentifierNode {
 public:
  IdentifierNode(const node::ServiceOptions& service, const IdentifierOptions& options);
  int run();

 private:
  void publish(const ilc::TrialControl& c);
  void publish(const ilc::ActuatorCommand& c);
  int estimate();

  node::ServiceOptions service_;
  IdentifierOptions options_;
  IdentifierCore core_;
  dds::DdsParticipant participant_;
  std::shared_ptr<dds::Notifier> notifier_;
  dds::Writer<ilc::TrialControl> control_;
  dds::Writer<ilc::ActuatorCommand> command_;
  dds::Writer<ilc::CommandTrial> command_trial_;
  node::CommandLog log_;
  node::StatusReporter reporter_;
  dds::Reader<ilc::ServiceStatus> status_;
  dds::Reader<ilc::TrialState> state_;
  dds::Reader<ilc::PlantTrial> plant_trial_;
  dds::Reader<ilc::SensorSample> sensor_;
};

int runIdentifier(const node::ServiceOptions& service, const IdentifierOptions& options);

}  // namespace flexarm::identifier
