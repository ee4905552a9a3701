#include "controller/controller_node.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <string>

#include "dds/topics.hpp"

namespace flexarm::controller {
namespace {

constexpr std::chrono::milliseconds kIdleWait{50};  // longest sleep between stop checks

const std::string kSensorTopic{dds::topic::kSensor};
const std::string kIlcInputTopic{dds::topic::kIlcInput};
const std::string kControlTopic{dds::topic::kTrialControl};

}  // namespace

ControllerNode::ControllerNode(const node::ServiceOptions& opts, const ExperimentConfig& cfg,
                               AnswerIn answer)
    : core_(cfg, opts.plant_id),
      participant_(opts.ddsOptions()),
      notifier_(std::make_shared<dds::Notifier>()),
      command_(participant_, dds::topic::kCommand, dds::profile::kLoopWriter),
      command_trial_(participant_, dds::topic::kCommandTrial, dds::profile::kTrialRecordWriter),
      log_(opts.plant_id, static_cast<std::uint32_t>(core_.trialSamples())),
      reporter_(participant_, ilc::ROLE_CONTROLLER, opts.plant_id),
      control_(participant_, dds::topic::kTrialControl, dds::profile::kControlReader,
               dds::ReaderMode::Queue, notifier_),
      ilc_input_(participant_, dds::topic::kIlcInput, dds::profile::kTrialReader,
                 dds::ReaderMode::Queue, notifier_) {
  if (answer == AnswerIn::kListener) {
    sensor_ = std::make_unique<dds::Reader<ilc::SensorSample>>(
        participant_, dds::topic::kSensor, dds::profile::kLoopReader,
        [this](const ilc::SensorSample& sample) {
          std::lock_guard<std::mutex> lock(core_mutex_);
          serveSensor(sample);
        });
  } else {
    sensor_ = std::make_unique<dds::Reader<ilc::SensorSample>>(
        participant_, dds::topic::kSensor, dds::profile::kLoopReader, dds::ReaderMode::Queue,
        notifier_);
  }
  spdlog::info(
      "controller for plant {}: N = {}, T = {} s, u_max = {} V, stale timeout {}, answers in "
      "the {} thread",
      opts.plant_id, core_.trialSamples(), cfg.sample_time, cfg.controller.u_max,
      cfg.controller.stale_timeout > 0.0 ? std::to_string(cfg.controller.stale_timeout) + " s"
                                         : std::string("off"),
      answer == AnswerIn::kListener ? "listener" : "loop");
}

void ControllerNode::publish(const ilc::ActuatorCommand& command) {
  if (command_.write(command)) {
    reporter_.countOut();
  } else {
    spdlog::warn("command for trial {} index {} was not written", command.trial(), command.index());
  }
}

void ControllerNode::handleControl() {
  while (std::optional<ilc::TrialControl> c = control_.try_pop()) {
    reporter_.countIn();
    if (core_.onControl(*c) == Disposition::kRejected) {
      const Rejection& r = core_.lastRejection();
      reporter_.reject(kControlTopic, r.field, r.value, r.why);
    } else if (core_.lastDisposition() == Disposition::kUsed) {
      spdlog::debug("trial control: trial {} attempt {} command {}", c->trial(), c->attempt(),
                    static_cast<unsigned>(c->command()));
    }
  }
}

void ControllerNode::handleIlcInputs() {
  while (std::optional<ilc::IlcInput> in = ilc_input_.try_pop()) {
    reporter_.countIn();
    switch (core_.onIlcInput(*in)) {
      case Disposition::kUsed:
        spdlog::info("holding the input for iteration {}", in->iteration());
        break;
      case Disposition::kRejected: {
        const Rejection& r = core_.lastRejection();
        reporter_.reject(kIlcInputTopic, r.field, r.value, r.why);
        break;
      }
      case Disposition::kIgnored:
        break;
    }
  }
}

// The latency-critical path: answer first, then do the bookkeeping.
void ControllerNode::serveSensor(const ilc::SensorSample& sample) {
  reporter_.countIn();
  if (std::optional<ilc::ActuatorCommand> cmd = core_.onSensor(sample, node::monotonicNs())) {
    publish(*cmd);
    log_.add(*cmd);
  } else if (core_.lastDisposition() == Disposition::kRejected) {
    const Rejection& r = core_.lastRejection();
    reporter_.reject(kSensorTopic, r.field, r.value, r.why);
  }
  afterSample();
}

void ControllerNode::afterSample() {
  if (std::optional<std::int32_t> k = core_.takeTrialWithoutInput()) {
    spdlog::error("trial {} started without an IlcInput for it: running with u_ilc = 0", *k);
  }
  if (std::optional<TrialSummary> s = core_.takeFinishedTrial()) {
    spdlog::info("trial {} attempt {} done: {} commands, {} samples lost, {} clamped, {} "
                 "rate-limited, {} answered again{}",
                 s->trial, s->attempt, s->answered, s->lost, s->clamped, s->rate_limited, s->answered_again,
                 s->zero_input ? ", without ILC input" : "");
    if (std::optional<ilc::CommandTrial> record = log_.take(s->trial, s->attempt)) {
      if (command_trial_.write(*record))
        reporter_.countOut();
      else
        spdlog::error("the command record of trial {} was not written", s->trial);
    }
  }
}

int ControllerNode::run() {
  reporter_.setReadyTrial(core_.readyTrial());
  while (!node::stopRequested()) {
    const std::uint64_t seen = notifier_->generation();  // before draining: no lost wake-up
    std::unique_lock<std::mutex> lock(core_mutex_);
    handleControl();
    handleIlcInputs();
    while (std::optional<ilc::SensorSample> s = sensor_->try_pop()) {  // AnswerIn::kLoop
      serveSensor(*s);
    }
    // Inputs, controls and samples all move what the controller is ready for (an input held
    // ahead counts only once its trial is next: readyTrial()); the status follows each change.
    if (core_.readyTrial() != reporter_.readyTrial()) reporter_.setReadyTrial(core_.readyTrial());
    // The attempt followed: the supervisor starts an attempt only once it is this one.
    if (const auto& f = core_.follower().current()) reporter_.setFollowed(f->trial, f->attempt);
    const std::uint64_t now = node::monotonicNs();
    if (std::optional<ilc::ActuatorCommand> stale = core_.staleCommand(now)) {
      publish(*stale);
      spdlog::warn("no sensor sample for trial {} index {} within the stale timeout: 0 V sent",
                   stale->trial(), stale->index());
    }
    if (core_.experimentDone()) {
      spdlog::info("experiment done");
      break;
    }
    const std::optional<std::uint64_t> stale_deadline = core_.staleDeadline();
    lock.unlock();
    reporter_.tick();
    auto wait = std::chrono::nanoseconds(kIdleWait);
    if (std::optional<std::uint64_t> deadline = stale_deadline) {
      // One nanosecond past the deadline: staleCommand() wants now > deadline.
      const auto until = std::chrono::nanoseconds(*deadline > now ? *deadline - now + 1 : 1);
      wait = std::min(wait, until);
    }
    notifier_->wait_until_change(seen, std::chrono::steady_clock::now() + wait);
  }
  reporter_.publish();
  node::deliverBeforeExit(participant_);
  if (core_.ignoredCount() > 0) {
    spdlog::debug("{} messages ignored (other plants, the identification trial, earlier "
                  "attempts)", core_.ignoredCount());
  }
  spdlog::info("attempts of the messages received: {}; {} inputs of earlier trials (stale)",
               core_.follower().summary(), core_.staleInputs());
  return 0;
}

}  // namespace flexarm::controller
