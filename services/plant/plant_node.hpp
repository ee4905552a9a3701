#pragma once
// PlantNode: the plant process's DDS side. Wires a PlantCore (and its PlantDriver) to
//   flexarm/trial_control Reader<TrialControl>  control_reader, Queue
//   flexarm/command       Reader<ActuatorCommand> loop_reader, Callback (lockstep: handled
//                                               there; realtime: stamped into a CommandInbox)
//   flexarm/sensor        Writer<SensorSample>  loop_writer
//   flexarm/plant_trial   Writer<PlantTrial>    trial_writer
//   flexarm/trial_state   Writer<TrialState>    the writer profile of the topic table
//                                               (services/dds/topics.cpp)
//   flexarm/plant_diagnostics Writer<PlantDiagnostics> (realtime: loop timing, every second
//                                               and at the end of each trial)
// and a StatusReporter(ROLE_PLANT) whose ready_trial is the trial it was last reset for.
// Both readers share one Notifier: the loop sleeps on it and wakes for a command or a control
// message, never by polling. Commands are taken in the listener thread, stamped with their
// arrival time, and (realtime) queued in a CommandInbox (no allocation) or (lockstep) handled
// at once, below. Sensor samples are published only while a trial runs.
//
// Clocks (see plant_driver.hpp for the contract with the driver):
//   lockstep  sample t+1 is taken as soon as the command for t is accepted, in the listener
//             thread that took the command: no hand-over to the loop thread per sample (a
//             process serving many rigs answers them all from one listener thread). The loop
//             thread publishes sample 0, acts on trial control, and watches the trial: the
//             loop readers are best effort, so sample t or its command can be lost (a
//             controller whose reader was not matched yet, a lossy network): without a
//             command for kResendAfter the same sample (same stamp) is published again, and
//             the controller answers it again with the same command. No command within
//             --command-timeout: abort. The core, the writers and the reporter are shared by
//             the two threads under one mutex.
//   realtime  samples at absolute deadlines t0 + t T (clock_nanosleep TIMER_ABSTIME on
//             CLOCK_MONOTONIC) and applies the command at budget x T after the sample's
//             publication (loop_timing.hpp); a command that had not arrived by then is a miss
//             and the previous command is held. The loop thread wakes twice per period (sample,
//             apply point), not per message. SCHED_FIFO and mlockall are requested before the
//             participant exists (--rt-priority; node/realtime.hpp).
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "dds/notifier.hpp"
#include "dds/participant.hpp"
#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "node/service_options.hpp"
#include "node/status_reporter.hpp"
#include "plant/command_inbox.hpp"
#include "plant/loop_timing.hpp"
#include "plant/plant_core.hpp"
#include "plant/plant_driver.hpp"

namespace flexarm::plant {

struct PlantOptions {
  ClockMode clock = ClockMode::Lockstep;
  double command_timeout = 2.0;  ///< lockstep: [s] to wait for each command
  double budget = 0.5;           ///< realtime: apply point as a fraction of T, in (0, 1)
  int rt_priority = 80;          ///< realtime: SCHED_FIFO priority, 0: default policy
  std::string latency_log;       ///< realtime: CSV of every sample's timing; empty: none
  /// realtime: missed commands in a row that abort the trial with 0 V (0: never). Two: the
  /// controller is gone (or hopelessly late) within two samples.
  int max_missed_in_row = 2;

  /// Throws std::invalid_argument naming the option: command_timeout finite and > 0,
  /// budget in (0, 1), rt_priority in 0 .. 99.
  void validate() const;
};

/// --clock lockstep|realtime, --command-timeout SECONDS, --budget FRACTION,
/// --rt-priority P, --max-missed-in-row N, --latency-log FILE.
void addPlantOptions(CLI::App& app, PlantOptions& options);

class PlantNode {
 public:
  /// Lockstep: a sample without a command for this long is published again.
  static constexpr std::chrono::milliseconds kResendAfter{200};

  /// Serves `service.plant_id` with `driver` and the experiment of service.config.
  /// Throws std::invalid_argument for invalid options or a lockstep clock with a driver that
  /// does not advance on write(); throws what DdsParticipant, Reader and Writer throw.
  PlantNode(const node::ServiceOptions& service, const PlantOptions& options,
            std::unique_ptr<PlantDriver> driver);
  ~PlantNode();

  PlantNode(const PlantNode&) = delete;
  PlantNode& operator=(const PlantNode&) = delete;

  /// Serves trial after trial until EXPERIMENT_DONE for its plant or node::stopRequested();
  /// returns the exit code (0).
  int run();

 private:
  void serveControl();
  void serveCommands();
  void handleControl(const ilc::TrialControl& control);
  void handleCommand(const ilc::ActuatorCommand& command, std::uint64_t arrival_ns);
  // Lockstep, in the listener thread: the command, then the next sample if it completed one.
  void stepOnCommand(const ilc::ActuatorCommand& command, std::uint64_t arrival_ns);
  // Counts a message of another plant (false: nothing more to do) or one of this plant, and
  // reports its rejection if any.
  bool account(bool other_plant, const std::optional<protocol::Rejection>& rejection);
  void publishDiagnostics(const LoopStats& stats, bool trial_summary);
  void finishTrialTiming();
  void publish(const Publications& out);
  void publishSample(const SampleResult& result);
  void runTrial();
  void runLockstep();
  void runRealtime();
  void waitForLoopPeers();
  bool abortOnStop();

  PlantOptions options_;
  std::uint32_t plant_id_;
  double sample_time_;
  std::unique_ptr<PlantDriver> driver_;
  PlantCore core_;
  std::mutex core_mutex_;  // lockstep: the command listener and the loop share what follows
  dds::DdsParticipant participant_;
  std::shared_ptr<dds::Notifier> notifier_;
  dds::Writer<ilc::SensorSample> sensor_;
  dds::Writer<ilc::PlantTrial> plant_trial_;
  dds::Writer<ilc::TrialState> trial_state_;
  dds::Writer<ilc::PlantDiagnostics> diagnostics_;
  node::StatusReporter reporter_;
  dds::Reader<ilc::TrialControl> control_;
  LoopTiming timing_;
  CommandInbox inbox_;
  CommandInbox::Batch batch_{};
  bool trial_timing_sent_ = false;
  dds::Reader<ilc::ActuatorCommand> command_;  // last: its listener starts after the rest
  std::uint64_t other_plant_ = 0;              ///< messages for other plants, ignored
  std::uint64_t overruns_ = 0;  ///< realtime: periods that started after their deadline
  std::optional<ilc::SensorSample> last_sample_;  ///< lockstep: the sample awaiting its command
  std::uint64_t resent_ = 0;  ///< lockstep: samples published again in this trial
};

/// The plant service's body: a SimulatedPlantDriver over service.config.simulator at
/// service.config.sample_time, served by a PlantNode.
int runPlant(const node::ServiceOptions& service, const PlantOptions& options);

}  // namespace flexarm::plant
