#include "learner/learner_node.hpp"

#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "dds/topics.hpp"

namespace flexarm::learner {
namespace {

using Clock = std::chrono::steady_clock;

double millis(Clock::duration d) {
  return std::chrono::duration<double, std::milli>(d).count();
}

}  // namespace

LearnerNode::LearnerNode(const node::ServiceOptions& options)
    : plant_(options.plant_id),
      core_(options.config),
      notifier_(std::make_shared<dds::Notifier>()),
      participant_(options.ddsOptions()),
      input_writer_(participant_, dds::topic::kIlcInput, dds::profile::kTrialWriter),
      plant_reader_(participant_, dds::topic::kPlantTrial, dds::profile::kTrialReader,
                    dds::ReaderMode::Queue, notifier_),
      estimate_reader_(participant_, dds::topic::kEstimateTrial, dds::profile::kTrialReader,
                       dds::ReaderMode::Queue, notifier_),
      control_reader_(participant_, dds::topic::kTrialControl, dds::profile::kControlReader,
                      dds::ReaderMode::Queue, notifier_),
      reporter_(participant_, ilc::ROLE_LEARNER, plant_) {
  spdlog::info("learner for plant {}: N = {}, T = {} s, lambda = {}, rho = {}, u_max = {} V",
               plant_, core_.samples(), core_.sampleTime(), options.config.ilc.lambda,
               options.config.ilc.rho, core_.inputLimit());
  pending_ = core_.initialInput(plant_);
  pending_received_.reset();
  publishPending();
  reporter_.publish();
}

void LearnerNode::publishPending() {
  if (!pending_) return;
  if (!input_writer_.write(*pending_)) {
    spdlog::error("ilc_input: the writer refused iteration {}; retrying", pending_->iteration());
    return;
  }
  reporter_.countOut();
  const std::int32_t iteration = pending_->iteration();
  if (pending_received_) {
    spdlog::info("published U({}) for plant {}: receipt of the second record to publication "
                 "{:.3f} ms",
                 iteration, plant_, millis(Clock::now() - *pending_received_));
  } else {
    spdlog::info("published U({}) (zeros) for plant {}", iteration, plant_);
  }
  pending_.reset();
  pending_received_.reset();
  reporter_.setReadyTrial(iteration);
}

void LearnerNode::handle(const Outcome& out, const char* topic, std::int32_t trial,
                         Clock::time_point received) {
  switch (out.disposition) {
    case Disposition::kHeld:
      // The missing indices are logged with the update or the refusal that follows.
      spdlog::debug("{} trial {}: held, waiting for the other record", topic, trial);
      return;
    case Disposition::kUpdated: {
      ++updates_;
      const ilc::IlcInput& in = *out.input;
      double peak = 0.0;
      for (double v : in.u()) peak = std::max(peak, std::abs(v));
      spdlog::info("trial {}: U({}) computed in {:.3f} ms, max |u| = {:.4f} V{}", trial,
                   in.iteration(), millis(out.update_time), peak,
                   out.missing.empty()
                       ? std::string()
                       : fmt::format(" (the estimator missed {} live samples: {})",
                                     out.missing.size(), formatIndices(out.missing)));
      if (pending_) {
        spdlog::error("ilc_input: iteration {} was never published; replaced by {}",
                      pending_->iteration(), in.iteration());
      }
      pending_ = in;
      pending_received_ = received;
      publishPending();
      return;
    }
    case Disposition::kOtherPlant:
      ++other_plant_;
      return;
    case Disposition::kIgnored:
      ++ignored_;
      reporter_.reject(topic, out.field, out.value, out.why);
      return;
    case Disposition::kRefused:
      ++refusals_;
      reporter_.reject(topic, out.field, out.value, out.why);
      spdlog::error("{} trial {}: refused ({}); no input for trial {} published{}", topic, trial,
                    out.reason(), trial + 1,
                    out.missing.empty()
                        ? std::string()
                        : fmt::format("; the estimator missed {} live samples: {}",
                                      out.missing.size(), formatIndices(out.missing)));
      return;
  }
}

int LearnerNode::run() {
  bool done = false;
  while (!done && !node::stopRequested()) {
    const std::uint64_t seen = notifier_->generation();
    // Records first, so that everything that came before EXPERIMENT_DONE is handled.
    for (const ilc::PlantTrial& t : plant_reader_.drain()) {
      reporter_.countIn();
      const Clock::time_point received = Clock::now();
      handle(core_.onPlantTrial(t, received), "plant_trial", t.trial(), received);
    }
    for (const ilc::EstimateTrial& e : estimate_reader_.drain()) {
      reporter_.countIn();
      const Clock::time_point received = Clock::now();
      handle(core_.onEstimateTrial(e, received), "estimate_trial", e.trial(), received);
    }
    for (const ilc::TrialControl& c : control_reader_.drain()) {
      reporter_.countIn();
      if (c.plant_id() != plant_) {
        ++other_plant_;
        continue;
      }
      if (c.command() == ilc::EXPERIMENT_DONE) {
        spdlog::info("EXPERIMENT_DONE after trial {}", c.trial());
        done = true;
      }
    }
    publishPending();
    reporter_.tick();
    if (!done) notifier_->wait_for_change(seen, std::chrono::milliseconds(50));
  }
  reporter_.publish();
  spdlog::info("learner for plant {} stops at iteration {}: {} updates, {} refused, {} ignored, "
               "{} for other plants",
               plant_, core_.iteration(plant_), updates_, refusals_, ignored_, other_plant_);
  return 0;
}

}  // namespace flexarm::learner
