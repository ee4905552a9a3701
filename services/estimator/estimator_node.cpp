#include "estimator/estimator_node.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <string>

#include "dds/topics.hpp"

namespace flexarm::estimator {
namespace {

constexpr std::chrono::milliseconds kIdleWait{50};  // longest sleep between stop checks

const std::string kSensorTopic{dds::topic::kSensor};
const std::string kPlantTrialTopic{dds::topic::kPlantTrial};
const std::string kControlTopic{dds::topic::kTrialControl};

}  // namespace

EstimatorNode::EstimatorNode(const node::ServiceOptions& opts)
    : core_(opts.config, opts.plant_id),
      participant_(opts.ddsOptions()),
      notifier_(std::make_shared<dds::Notifier>()),
      arm_estimate_(participant_, dds::topic::kArmEstimate, dds::profile::kLoopWriter),
      estimate_trial_(participant_, dds::topic::kEstimateTrial, dds::profile::kTrialRecordWriter),
      reporter_(participant_, ilc::ROLE_ESTIMATOR, opts.plant_id),
      control_(participant_, dds::topic::kTrialControl, dds::profile::kControlReader,
               dds::ReaderMode::Queue, notifier_),
      plant_trial_(participant_, dds::topic::kPlantTrial, dds::profile::kTrialReader,
                   dds::ReaderMode::Queue, notifier_),
      sensor_(participant_, dds::topic::kSensor, dds::profile::kLoopReader, dds::ReaderMode::Queue,
              notifier_) {
  spdlog::info("estimator for plant {}: {} estimator, N = {}", opts.plant_id, core_.kind(),
               core_.trialSamples());
}

void EstimatorNode::rejected(const std::string& topic) {
  const Rejection& r = core_.lastRejection();
  reporter_.reject(topic, r.field, r.value, r.why);
}

void EstimatorNode::updateStatus() {
  if (core_.readyTrial() != reporter_.readyTrial()) reporter_.setReadyTrial(core_.readyTrial());
  if (const auto& f = core_.follower().current()) reporter_.setFollowed(f->trial, f->attempt);
}

void EstimatorNode::handleControl() {
  while (std::optional<ilc::TrialControl> c = control_.try_pop()) {
    reporter_.countIn();
    if (core_.onControl(*c) == Disposition::kRejected) rejected(kControlTopic);
    updateStatus();
  }
}

void EstimatorNode::handleSensor(const ilc::SensorSample& sample) {
  reporter_.countIn();
  if (std::optional<ilc::ArmAngleEstimate> e = core_.onSensor(sample)) {
    if (arm_estimate_.write(*e)) reporter_.countOut();
  } else if (core_.lastDisposition() == Disposition::kRejected) {
    rejected(kSensorTopic);
  }
  updateStatus();
}

void EstimatorNode::handlePlantTrial(const ilc::PlantTrial& record) {
  reporter_.countIn();
  std::optional<ilc::EstimateTrial> out = core_.onPlantTrial(record);
  if (!out) {
    if (core_.lastDisposition() == Disposition::kRejected) {
      rejected(kPlantTrialTopic);
    } else if (core_.lastDisposition() == Disposition::kUsed) {
      spdlog::info("trial {} aborted ({}): no estimate", record.trial(), record.reason());
    }
    return;
  }
  if (!estimate_trial_.write(*out)) {
    spdlog::error("EstimateTrial {} was not written", out->trial());
    return;
  }
  reporter_.countOut();
  if (out->missing().empty()) {
    spdlog::info("trial {}: estimate over {} samples published", out->trial(),
                 out->theta_a_hat().size());
  } else {
    spdlog::warn(
        "trial {} attempt {}: estimate over {} samples published; {} were never received live "
        "(first missing index {})",
        out->trial(), out->attempt(), out->theta_a_hat().size(), out->missing().size(), out->missing().front());
  }
}

int EstimatorNode::run() {
  reporter_.setReadyTrial(core_.readyTrial());
  while (!node::stopRequested()) {
    const std::uint64_t seen = notifier_->generation();  // before draining: no lost wake-up
    handleControl();
    while (std::optional<ilc::SensorSample> s = sensor_.try_pop()) handleSensor(*s);
    while (std::optional<ilc::PlantTrial> r = plant_trial_.try_pop()) handlePlantTrial(*r);
    if (core_.experimentDone()) {
      spdlog::info("experiment done");
      break;
    }
    reporter_.tick();
    notifier_->wait_for_change(seen, kIdleWait);
  }
  reporter_.publish();
  node::deliverBeforeExit(participant_);
  if (core_.ignoredCount() > 0) {
    spdlog::debug("{} messages ignored (other plants, the identification trial, other "
                  "attempts)", core_.ignoredCount());
  }
  spdlog::info("attempts of the messages received: {}", core_.follower().summary());
  return 0;
}

}  // namespace flexarm::estimator
