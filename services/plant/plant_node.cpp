#include "plant/plant_node.hpp"

#include <spdlog/spdlog.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "dds/topics.hpp"

namespace flexarm::plant {
namespace {

using std::chrono::milliseconds;
using std::chrono::nanoseconds;
using std::chrono::steady_clock;

constexpr milliseconds kIdleWait{50};

std::string_view writerProfile(std::string_view topic) {
  return dds::topic_spec(topic).writer_profile;
}
std::string_view readerProfile(std::string_view topic) {
  return dds::topic_spec(topic).reader_profile;
}

// Sleeps until CLOCK_MONOTONIC reaches `deadline_ns` (absolute); returns at once if it has.
void sleepUntil(std::uint64_t deadline_ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns / 1000000000ull);
  ts.tv_nsec = static_cast<long>(deadline_ns % 1000000000ull);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

double elapsedMs(std::uint64_t from_ns, std::uint64_t to_ns) {
  return static_cast<double>(to_ns - from_ns) * 1e-6;
}

}  // namespace

void PlantOptions::validate() const {
  if (!std::isfinite(command_timeout) || command_timeout <= 0.0)
    throw std::invalid_argument("--command-timeout must be finite and > 0, got " +
                                std::to_string(command_timeout));
  if (!std::isfinite(budget) || budget <= 0.0 || budget >= 1.0)
    throw std::invalid_argument("--budget must be in (0, 1), got " + std::to_string(budget));
}

void addPlantOptions(CLI::App& app, PlantOptions& options) {
  app.add_option_function<std::string>(
         "--clock",
         [&options](const std::string& name) {
           options.clock = name == "realtime" ? ClockMode::Realtime : ClockMode::Lockstep;
         },
         "lockstep: each sample waits for the previous command (simulation); "
         "realtime: samples on absolute deadlines at T")
      ->check(CLI::IsMember({"lockstep", "realtime"}))
      ->default_str(clockModeName(options.clock));
  app.add_option("--command-timeout", options.command_timeout,
                 "lockstep: seconds to wait for each command before aborting the trial")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--budget", options.budget,
                 "realtime: apply point within the period, as a fraction of T, in (0, 1)")
      ->check(CLI::Validator(
          [](const std::string& text) {
            double v = 0.0;
            const bool ok = CLI::detail::lexical_cast(text, v) && v > 0.0 && v < 1.0;
            return ok ? std::string() : "must be a number in (0, 1), got " + text;
          },
          "in (0, 1)"))
      ->capture_default_str();
}

PlantNode::PlantNode(const node::ServiceOptions& service, const PlantOptions& options,
                     std::unique_ptr<PlantDriver> driver)
    : options_(options),
      plant_id_(service.plant_id),
      sample_time_(service.config.sample_time),
      driver_([&] {
        options.validate();
        if (!driver) throw std::invalid_argument("PlantNode: no driver");
        if (options.clock == ClockMode::Lockstep && !driver->advancesOnWrite())
          throw std::invalid_argument(
              "--clock lockstep needs a driver whose time advances on write() (a simulator); "
              "run a physical rig with --clock realtime");
        return std::move(driver);
      }()),
      core_(PlantCoreSettings{service.plant_id, service.config.trialSamples(), options.clock},
            *driver_),
      participant_(service.ddsOptions()),
      notifier_(std::make_shared<dds::Notifier>()),
      sensor_(participant_, dds::topic::kSensor, writerProfile(dds::topic::kSensor)),
      plant_trial_(participant_, dds::topic::kPlantTrial, writerProfile(dds::topic::kPlantTrial)),
      trial_state_(participant_, dds::topic::kTrialState, writerProfile(dds::topic::kTrialState)),
      reporter_(participant_, ilc::ROLE_PLANT, service.plant_id),
      control_(participant_, dds::topic::kTrialControl, readerProfile(dds::topic::kTrialControl),
               dds::ReaderMode::Queue, notifier_),
      command_(participant_, dds::topic::kCommand, readerProfile(dds::topic::kCommand),
               dds::ReaderMode::Queue, notifier_) {}

PlantNode::~PlantNode() { driver_->stop(); }

int PlantNode::run() {
  spdlog::info("plant {}: {} clock, N = {}, T = {} s, {}", plant_id_, clockModeName(options_.clock),
               core_.settings().samples, sample_time_, driver_->describe());
  reporter_.publish();
  while (!node::stopRequested()) {
    const std::uint64_t seen = notifier_->generation();
    serveControl();
    if (core_.experimentDone()) break;
    if (core_.running()) {
      runTrial();
      continue;
    }
    serveCommands();
    reporter_.tick();
    notifier_->wait_for_change(seen, kIdleWait);
  }
  driver_->stop();
  reporter_.publish();
  spdlog::info("plant {}: {} ({} messages for other plants ignored)", plant_id_,
               core_.experimentDone() ? "experiment done" : "stopped", other_plant_);
  return 0;
}

void PlantNode::serveControl() {
  for (const ilc::TrialControl& c : control_.drain()) handleControl(c);
}

void PlantNode::serveCommands() {
  for (const ilc::ActuatorCommand& c : command_.drain()) handleCommand(c);
}

void PlantNode::handleControl(const ilc::TrialControl& c) {
  const ControlResult r = core_.onControl(c, node::monotonicNs());
  using Kind = ControlResult::Kind;
  if (r.kind == Kind::kOtherPlant) {
    ++other_plant_;
    return;
  }
  reporter_.countIn();
  if (r.rejection)
    reporter_.reject(r.rejection->topic, r.rejection->field, r.rejection->value, r.rejection->why);
  publish(r.out);
  switch (r.kind) {
    case Kind::kReset:
      reporter_.setReadyTrial(c.trial());
      spdlog::info("plant {}: trial {} reset, ready", plant_id_, c.trial());
      break;
    case Kind::kStarted:
      spdlog::info("plant {}: trial {} started", plant_id_, c.trial());
      break;
    case Kind::kExperimentDone:
      spdlog::info("plant {}: EXPERIMENT_DONE", plant_id_);
      break;
    default:
      break;
  }
}

void PlantNode::handleCommand(const ilc::ActuatorCommand& c) {
  const CommandResult r = core_.onCommand(c, node::monotonicNs());
  if (r.kind == CommandResult::Kind::kOtherPlant) {
    ++other_plant_;
    return;
  }
  reporter_.countIn();
  if (r.rejection)
    reporter_.reject(r.rejection->topic, r.rejection->field, r.rejection->value, r.rejection->why);
  publish(r.out);
}

void PlantNode::publish(const Publications& out) {
  if (out.trial) {
    const ilc::PlantTrial& t = *out.trial;
    if (!plant_trial_.write(t))
      spdlog::error("plant {}: PlantTrial {} was refused by DDS", plant_id_, t.trial());
    reporter_.countOut();
    const double ms = elapsedMs(t.start_ns(), t.end_ns());
    if (t.outcome() == ilc::TRIAL_COMPLETED)
      spdlog::info("plant {}: trial {} completed: {} samples in {:.1f} ms, {} missed commands{}",
                   plant_id_, t.trial(), t.theta_m().size(), ms, t.missed_commands(),
                   overruns_ > 0 ? ", " + std::to_string(overruns_) + " late periods" : "");
    else
      spdlog::warn("plant {}: trial {} aborted after {} samples ({:.1f} ms): {}", plant_id_,
                   t.trial(), t.theta_m().size(), ms, t.reason().to_string());
  }
  for (const ilc::TrialState& s : out.states) {
    trial_state_.write(s);
    reporter_.countOut();
  }
}

void PlantNode::publishSample(const SampleResult& r) {
  if (r.sample) {
    sensor_.write(*r.sample);
    reporter_.countOut();
  }
  publish(r.out);
}

bool PlantNode::abortOnStop() {
  if (!node::stopRequested()) return false;
  publish(core_.abort("plant stopped by a signal", node::monotonicNs()));
  return true;
}

void PlantNode::waitForLoopPeers() {
  // The first sample is best-effort: make sure a controller can hear it. Normally matched
  // long before START; the wait ends as soon as both endpoints are.
  const auto deadline =
      steady_clock::now() + nanoseconds(static_cast<std::int64_t>(options_.command_timeout * 1e9));
  while ((sensor_.matched() == 0 || command_.matched() == 0) && !node::stopRequested() &&
         steady_clock::now() < deadline) {
    sensor_.wait_for_matched(1, milliseconds(20));
    command_.wait_for_matched(1, milliseconds(20));
  }
  if (sensor_.matched() == 0 || command_.matched() == 0)
    spdlog::warn("plant {}: trial {} starts with {} sensor readers and {} command writers matched",
                 plant_id_, core_.trial(), sensor_.matched(), command_.matched());
}

void PlantNode::runTrial() {
  overruns_ = 0;
  waitForLoopPeers();
  if (options_.clock == ClockMode::Lockstep)
    runLockstep();
  else
    runRealtime();
}

void PlantNode::runLockstep() {
  const auto timeout = nanoseconds(static_cast<std::int64_t>(options_.command_timeout * 1e9));
  while (core_.running()) {
    if (abortOnStop()) return;
    if (core_.wantsSample()) {
      publishSample(core_.nextSample(node::monotonicNs()));
      continue;
    }
    // Awaiting the command for index(): wait on the readers' Notifier.
    const auto deadline = steady_clock::now() + timeout;
    while (core_.awaitingCommand()) {
      const std::uint64_t seen = notifier_->generation();
      serveCommands();
      if (!core_.awaitingCommand()) break;
      serveControl();
      if (!core_.awaitingCommand() || node::stopRequested()) break;
      const auto now = steady_clock::now();
      if (now >= deadline) {
        publish(core_.commandTimeout(node::monotonicNs(), options_.command_timeout));
        break;
      }
      notifier_->wait_until_change(seen, std::min(deadline, now + kIdleWait));
    }
    reporter_.tick();
  }
}

void PlantNode::runRealtime() {
  const auto period_ns = static_cast<std::uint64_t>(std::llround(sample_time_ * 1e9));
  const auto budget_ns = static_cast<std::uint64_t>(std::llround(options_.budget * period_ns));
  const std::uint64_t t0 = node::monotonicNs();
  for (std::uint64_t t = 0; core_.running(); ++t) {
    const std::uint64_t due = t0 + t * period_ns;
    sleepUntil(due);
    if (node::monotonicNs() > due + period_ns / 2) ++overruns_;
    serveControl();
    serveCommands();  // late ones are rejected
    if (!core_.running() || abortOnStop()) return;
    publishSample(core_.nextSample(node::monotonicNs()));
    if (!core_.running()) return;

    const std::uint64_t apply = due + budget_ns;
    while (core_.awaitingCommand() && !core_.hasHeldCommand()) {
      const std::uint64_t seen = notifier_->generation();
      serveCommands();
      if (core_.hasHeldCommand()) break;
      serveControl();
      const std::uint64_t now = node::monotonicNs();
      if (!core_.awaitingCommand() || now >= apply) break;
      notifier_->wait_until_change(seen, steady_clock::now() + nanoseconds(apply - now));
    }
    if (!core_.awaitingCommand()) return;
    sleepUntil(apply);
    const ApplyResult a = core_.applyPoint(node::monotonicNs());
    if (a.missed)
      spdlog::debug("plant {}: trial {} t = {}: no command by the apply point, held {} V",
                    plant_id_, core_.trial(), t, a.applied);
    publish(a.out);
    reporter_.tick();
  }
}

int runPlant(const node::ServiceOptions& service, const PlantOptions& options) {
  auto driver =
      std::make_unique<SimulatedPlantDriver>(service.config.simulator, service.config.sample_time);
  PlantNode node(service, options, std::move(driver));
  return node.run();
}

}  // namespace flexarm::plant
