#pragma once
// SupervisorNode: the supervisor's DDS role. Reads status, trial state and the trial records;
// writes trial control; prints one progress line per trial on stdout, followed by the plant's
// loop timing for that trial when the plant publishes it (realtime clock: PlantDiagnostics
// with trial_summary).
#include <map>
#include <memory>

#include "dds/participant.hpp"
#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "flexarm_idl/flexarm.h"
#include "node/service_options.hpp"
#include "node/status_reporter.hpp"
#include "supervisor/supervisor_core.hpp"

namespace flexarm::supervisor {

class SupervisorNode {
 public:
  /// Throws what DdsParticipant, Reader and Writer throw, and std::invalid_argument for
  /// settings the core rejects.
  SupervisorNode(const node::ServiceOptions& options, const SupervisorSettings& settings);

  /// Runs until the experiment is done (returns 0), failed (1) or a stop was requested (130).
  int run();

 private:
  void publish(const ilc::TrialControl& c);
  void printTiming();

  std::shared_ptr<dds::Notifier> notifier_;
  dds::DdsParticipant participant_;
  dds::Reader<ilc::ServiceStatus> status_;
  dds::Reader<ilc::TrialState> state_;
  dds::Reader<ilc::PlantTrial> plant_trial_;
  dds::Reader<ilc::EstimateTrial> estimate_trial_;
  dds::Reader<ilc::PlantDiagnostics> diagnostics_;
  dds::Reader<ilc::IlcInput> ilc_input_;  ///< read for the learner's request (purpose)
  dds::Writer<ilc::TrialControl> control_;
  node::StatusReporter reporter_;
  std::uint32_t plant_id_;
  SupervisorCore core_;
  std::map<std::int32_t, ilc::PlantDiagnostics> timing_;  ///< per trial, not printed yet
  std::int32_t progress_through_ = -1;  ///< the last trial whose progress line is printed
};

}  // namespace flexarm::supervisor
