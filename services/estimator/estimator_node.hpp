#pragma once
// EstimatorNode: the estimator process's DDS side. Wires an EstimatorCore to
//   flexarm/sensor         Reader<SensorSample>      loop_reader,    Queue
//   flexarm/plant_trial    Reader<PlantTrial>        trial_reader,   Queue
//   flexarm/trial_control  Reader<TrialControl>      control_reader, Queue
//   flexarm/arm_estimate   Writer<ArmAngleEstimate>  loop_writer
//   flexarm/estimate_trial Writer<EstimateTrial>     trial_writer
// and a StatusReporter(ROLE_ESTIMATOR) whose ready_trial is the trial the core has reset for.
// Each pass of the loop handles control first, then the queued samples, then trial records,
// so the samples of a trial that arrived before its PlantTrial count as received.
#include <memory>

#include "dds/notifier.hpp"
#include "dds/participant.hpp"
#include "dds/reader.hpp"
#include "dds/writer.hpp"
#include "estimator/estimator_core.hpp"
#include "node/service_options.hpp"
#include "node/status_reporter.hpp"

namespace flexarm::estimator {

class EstimatorNode {
 public:
  // Throws what EstimatorCore, DdsParticipant, Reader and Writer throw.
  explicit EstimatorNode(const node::ServiceOptions& opts);

  EstimatorNode(const EstimatorNode&) = delete;
  EstimatorNode& operator=(const EstimatorNode&) = delete;

  // Serves until EXPERIMENT_DONE for its plant (after the records already received) or
  // node::stopRequested(); returns the exit code (0).
  int run();

 private:
  void handleControl();
  void handleSensor(const ilc::SensorSample& sample);
  void handlePlantTrial(const ilc::PlantTrial& record);
  void rejected(const std::string& topic);
  void updateStatus();

  EstimatorCore core_;
  dds::DdsParticipant participant_;
  std::shared_ptr<dds::Notifier> notifier_;
  dds::Writer<ilc::ArmAngleEstimate> arm_estimate_;
  dds::Writer<ilc::EstimateTrial> estimate_trial_;
  node::StatusReporter reporter_;
  dds::Reader<ilc::TrialControl> control_;
  dds::Reader<ilc::PlantTrial> plant_trial_;
  dds::Reader<ilc::SensorSample> sensor_;
};

}  // namespace flexarm::estimator
