#include "supervisor/supervisor_node.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "dds/topics.hpp"
#include "reference/s_curve.hpp"

namespace flexarm::supervisor {

namespace {
double nowSeconds() { return static_cast<double>(node::monotonicNs()) * 1e-9; }
}  // namespace

SupervisorNode::SupervisorNode(const node::ServiceOptions& o, const SupervisorSettings& s)
    : notifier_(std::make_shared<dds::Notifier>()),
      participant_(o.ddsOptions()),
      status_(participant_, dds::topic::kStatus, dds::profile::kStatusReader,
              dds::ReaderMode::Queue, notifier_),
      state_(participant_, dds::topic::kTrialState, dds::profile::kControlReader,
             dds::ReaderMode::Queue, notifier_),
      plant_trial_(participant_, dds::topic::kPlantTrial, dds::profile::kTrialReader,
                   dds::ReaderMode::Queue, notifier_),
      estimate_trial_(participant_, dds::topic::kEstimateTrial, dds::profile::kTrialReader,
                      dds::ReaderMode::Queue, notifier_),
      diagnostics_(participant_, dds::topic::kPlantDiagnostics,
                   dds::topic_spec(dds::topic::kPlantDiagnostics).reader_profile,
                   dds::ReaderMode::Queue, notifier_),
      ilc_input_(participant_, dds::topic::kIlcInput, dds::profile::kTrialReader,
                 dds::ReaderMode::Queue, notifier_),
      control_(participant_, dds::topic::kTrialControl, dds::profile::kControlWriter),
      reporter_(participant_, ilc::ROLE_SUPERVISOR, o.plant_id),
      plant_id_(o.plant_id),
      core_(s, sampleSCurve(o.config.reference, o.config.sample_time).angle) {}

void SupervisorNode::publish(const ilc::TrialControl& c) {
  if (!control_.write(c)) spdlog::error("could not publish trial control for trial {}", c.trial());
  reporter_.countOut();
}

// "  timing: ..." after the progress line of its trial, once both are there.
void SupervisorNode::printTiming() {
  for (auto it = timing_.begin(); it != timing_.end();) {
    if (it->first > progress_through_) break;
    const ilc::PlantDiagnostics& d = it->second;
    const auto us = [](unsigned long long ns) { return static_cast<double>(ns) * 1e-3; };
    std::printf(
        "%s  timing: %u samples at %.1f Hz; latency p50 %.0f us, p90 %.0f us, p99 %.0f us, max "
        "%.0f us; %u misses of %.0f us budget (longest run %u), %u late samples\n",
        node::rigTag().c_str(), d.samples(), d.rate_hz(), us(d.latency_p50_ns()), us(d.latency_p90_ns()),
        us(d.latency_p99_ns()), us(d.latency_max_ns()), d.misses(), us(d.budget_ns()),
        d.longest_miss_run(), d.late_samples());
    std::fflush(stdout);
    it = timing_.erase(it);
  }
}

int SupervisorNode::run() {
  reporter_.publish();
  while (!node::stopRequested()) {
    const std::uint64_t seen = notifier_->generation();
    const auto received = [this](const std::optional<Rejection>& r) {
      reporter_.countIn();
      if (r) reporter_.reject(*r);
    };
    for (auto& m : status_.drain()) received(core_.onStatus(m, nowSeconds()));
    for (auto& m : state_.drain()) received(core_.onTrialState(m));
    for (auto& m : plant_trial_.drain()) received(core_.onPlantTrial(m));
    for (auto& m : estimate_trial_.drain()) received(core_.onEstimateTrial(m));
    for (auto& m : ilc_input_.drain()) received(core_.onIlcInput(m));
    for (auto& m : diagnostics_.drain())
      if (m.plant_id() == plant_id_ && m.trial_summary()) timing_[m.trial()] = m;
    const SupervisorCore::Action a = core_.step(nowSeconds());
    for (const std::string& line : a.log) {
      std::printf("%s%s\n", node::rigTag().c_str(), line.c_str());
      std::fflush(stdout);
    }
    if (a.progress) progress_through_ = std::max(progress_through_, a.progress->trial);
    printTiming();
    if (a.control) {
      publish(*a.control);
      reporter_.setReadyTrial(a.control->trial());
    }
    if (core_.done() || core_.failed()) break;
    reporter_.tick();
    notifier_->wait_for_change(seen, std::chrono::milliseconds(50));
  }
  if (core_.staleCount() > 0)
    spdlog::info("{} trial states and records of earlier attempts received (late, or history)",
                 core_.staleCount());
  if (!core_.done()) {
    // Failed or interrupted: tell every service to finish so that nothing is left running.
    ilc::TrialControl c;
    c.plant_id(plant_id_);
    c.command(ilc::EXPERIMENT_DONE);
    publish(c);
  }
  // The last command (EXPERIMENT_DONE) is re-sent until every reader has it.
  control_.wait_for_matched(1, std::chrono::milliseconds(100));
  node::deliverBeforeExit(participant_);
  if (node::stopRequested() && !core_.done()) return 130;
  return core_.done() ? 0 : 1;
}

}  // namespace flexarm::supervisor
