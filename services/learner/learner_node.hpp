#pragma once
// LearnerNode: LearnerCore on DDS for one plant (--plant-id).
//
//   reads   flexarm/plant_trial, flexarm/estimate_trial   (trial_reader, Queue)
//           flexarm/trial_control                          (control_reader, Queue)
//   writes  flexarm/ilc_input                              (trial_writer)
//           flexarm/status                                 (ROLE_LEARNER; ready_trial = the
//                                                           highest iteration published)
// At construction it publishes IlcInput{P, 0, T, zeros}. The DDS listeners only queue
// samples; run() does the ILC updates in the calling thread and returns 0 on
// TrialControl{P, EXPERIMENT_DONE} (after handling every record received before it) or when
// a stop is requested (SIGINT/SIGTERM).
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>

#include "dds/notifier.hpp"
#include "dds/participant.hpp"
#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "learner/learner_core.hpp"
#include "node/service_options.hpp"
#include "node/status_reporter.hpp"

namespace flexarm::learner {

class LearnerNode {
 public:
  // Designs the ILC and creates the DDS entities. Throws what LearnerCore and the DDS layer
  // throw (std::invalid_argument, std::runtime_error).
  explicit LearnerNode(const node::ServiceOptions& options);

  LearnerNode(const LearnerNode&) = delete;
  LearnerNode& operator=(const LearnerNode&) = delete;

  // The loop; returns the process exit code.
  int run();

 private:
  void handle(const Outcome& out, const char* topic, std::int32_t trial,
              std::chrono::steady_clock::time_point received);
  void publishPending();

  std::uint32_t plant_;
  LearnerCore core_;
  std::shared_ptr<dds::Notifier> notifier_;
  dds::DdsParticipant participant_;
  dds::Writer<ilc::IlcInput> input_writer_;
  dds::Reader<ilc::PlantTrial> plant_reader_;
  dds::Reader<ilc::EstimateTrial> estimate_reader_;
  dds::Reader<ilc::TrialControl> control_reader_;
  node::StatusReporter reporter_;

  // An input the writer refused (full history); retried every loop turn.
  std::optional<ilc::IlcInput> pending_;
  std::optional<std::chrono::steady_clock::time_point> pending_received_;
  std::uint64_t updates_ = 0, refusals_ = 0, ignored_ = 0, other_plant_ = 0;
};

}  // namespace flexarm::learner
