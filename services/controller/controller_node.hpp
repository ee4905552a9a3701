#pragma once
// ControllerNode: the controller process's DDS side. Wires a ControllerCore to
//   flexarm/sensor        Reader<SensorSample>    loop_reader,    Callback (answered in the
//                                                 listener thread) or Queue (--answer loop)
//   flexarm/ilc_input     Reader<IlcInput>        trial_reader,   Queue
//   flexarm/trial_control Reader<TrialControl>    control_reader, Queue
//   flexarm/command       Writer<ActuatorCommand> loop_writer
//   flexarm/command_trial Writer<CommandTrial>    trial_record_writer: every command of a
//                                                 trial (CommandLog), once its sample N came
// and a StatusReporter(ROLE_CONTROLLER) whose ready_trial is the highest iteration an input
// is held for. The loop wakes on the readers' shared Notifier, handles control and inputs
// before samples (a RESET k is acted on before the samples of trial k it precedes), and wakes
// by itself for the stale-data deadline.
//
// Answering a sample (AnswerIn):
//   kListener  in Fast DDS's listener thread, as the sample is taken: no hand-over to another
//              thread on the latency path (the default; README "Real time" has the numbers);
//              the core is shared with the loop thread under a mutex;
//   kLoop      the listener queues the sample and wakes the loop thread, which answers it.
#include <memory>
#include <mutex>

#include "controller/controller_core.hpp"
#include "dds/notifier.hpp"
#include "dds/participant.hpp"
#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "node/command_log.hpp"
#include "node/service_options.hpp"
#include "node/status_reporter.hpp"

namespace flexarm::controller {

enum class AnswerIn { kListener, kLoop };

class ControllerNode {
 public:
  // `cfg` is the experiment to serve (normally opts.config, possibly with overrides).
  // Throws what ControllerCore, DdsParticipant, Reader and Writer throw.
  ControllerNode(const node::ServiceOptions& opts, const ExperimentConfig& cfg,
                 AnswerIn answer = AnswerIn::kListener);

  ControllerNode(const ControllerNode&) = delete;
  ControllerNode& operator=(const ControllerNode&) = delete;

  // Serves until EXPERIMENT_DONE for its plant or node::stopRequested(); returns the exit
  // code (0).
  int run();

 private:
  void handleControl();
  void handleIlcInputs();
  void serveSensor(const ilc::SensorSample& sample);
  void publish(const ilc::ActuatorCommand& command);
  void afterSample();

  ControllerCore core_;
  std::mutex core_mutex_;  // kListener: the listener thread and the loop share core_
  dds::DdsParticipant participant_;
  std::shared_ptr<dds::Notifier> notifier_;
  dds::Writer<ilc::ActuatorCommand> command_;
  dds::Writer<ilc::CommandTrial> command_trial_;
  node::CommandLog log_;  // the running trial's commands (under core_mutex_)
  node::StatusReporter reporter_;
  dds::Reader<ilc::TrialControl> control_;
  dds::Reader<ilc::IlcInput> ilc_input_;
  // Last: its listener starts after the rest exists.
  std::unique_ptr<dds::Reader<ilc::SensorSample>> sensor_;
};

}  // namespace flexarm::controller
