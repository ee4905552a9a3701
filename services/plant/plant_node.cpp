#include "plant/plant_node.hpp"

#include <spdlog/spdlog.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <fstream>
#include <stdexcept>
#include <string>

#include "dds/topics.hpp"
#include "model/rig_spread.hpp"
#include "node/realtime.hpp"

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

// N of the identification trial, or 0 (the plant refuses it) when the config's duration is
// not usable at this sample time.
int identificationSamples(const ExperimentConfig& cfg) {
  try {
    return cfg.identificationSamples();
  } catch (const std::invalid_argument&) {
    return 0;
  }
}

double elapsedMs(std::uint64_t from_ns, std::uint64_t to_ns) {
  return static_cast<double>(to_ns - from_ns) * 1e-6;
}

double us(std::uint64_t ns) { return static_cast<double>(ns) * 1e-3; }

// Diagnostics windows of about one second.
std::size_t windowSamples(double sample_time) {
  return static_cast<std::size_t>(std::max(1.0, std::round(1.0 / sample_time)));
}

}  // namespace

void PlantOptions::validate() const {
  if (!std::isfinite(command_timeout) || command_timeout <= 0.0)
    throw std::invalid_argument("--command-timeout must be finite and > 0, got " +
                                std::to_string(command_timeout));
  if (!std::isfinite(budget) || budget <= 0.0 || budget >= 1.0)
    throw std::invalid_argument("--budget must be in (0, 1), got " + std::to_string(budget));
  if (rt_priority < 0 || rt_priority > 99)
    throw std::invalid_argument("--rt-priority must be in 0 .. 99, got " +
                                std::to_string(rt_priority));
  if (max_missed_in_row < 0)
    throw std::invalid_argument("--max-missed-in-row must be >= 0, got " +
                                std::to_string(max_missed_in_row));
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
  app.add_option("--rt-priority", options.rt_priority,
                 "realtime: SCHED_FIFO priority of the process (1 .. 99), set with mlockall "
                 "before DDS starts; 0: default policy. Refused: a warning, and on")
      ->check(CLI::Range(0, 99))
      ->capture_default_str();
  app.add_option("--max-missed-in-row", options.max_missed_in_row,
                 "realtime: this many missed commands in a row abort the trial with 0 V "
                 "applied (0: never; the trial goes on holding the last command)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--latency-log", options.latency_log,
                 "realtime: append every sample's timing to this CSV at the end of each trial "
                 "(trial,index,published_ns,latency_ns,missed,wake_ns; latency -1: no command)");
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
      core_(PlantCoreSettings{service.plant_id, service.config.trialSamples(), options.clock,
                              identificationSamples(service.config), options.max_missed_in_row},
            *driver_),
      participant_(service.ddsOptions()),
      notifier_(std::make_shared<dds::Notifier>()),
      sensor_(participant_, dds::topic::kSensor, writerProfile(dds::topic::kSensor)),
      plant_trial_(participant_, dds::topic::kPlantTrial, writerProfile(dds::topic::kPlantTrial)),
      trial_state_(participant_, dds::topic::kTrialState, writerProfile(dds::topic::kTrialState)),
      diagnostics_(participant_, dds::topic::kPlantDiagnostics,
                   writerProfile(dds::topic::kPlantDiagnostics)),
      reporter_(participant_, ilc::ROLE_PLANT, service.plant_id),
      control_(participant_, dds::topic::kTrialControl, dds::profile::kPlantControlReader,
               dds::ReaderMode::Queue, notifier_),
      timing_(service.config.sample_time, options.budget,
              windowSamples(service.config.sample_time)),
      command_(participant_, dds::topic::kCommand, readerProfile(dds::topic::kCommand),
               [this](const ilc::ActuatorCommand& c) {
                 const std::uint64_t arrival = node::monotonicNs();  // stamped as it is taken
                 if (options_.clock == ClockMode::Lockstep) {
                   stepOnCommand(c, arrival);
                   return;
                 }
                 inbox_.push(c, arrival);
                 notifier_->notify();
               }) {}

PlantNode::~PlantNode() { driver_->stop(); }

int PlantNode::run() {
  spdlog::info("plant {}: {} clock, N = {}, T = {} s, {}", plant_id_, clockModeName(options_.clock),
               core_.settings().samples, sample_time_, driver_->describe());
  std::unique_lock<std::mutex> lock(core_mutex_);
  reporter_.publish();
  while (!node::stopRequested()) {
    const std::uint64_t seen = notifier_->generation();
    serveControl();
    if (core_.experimentDone()) break;
    if (core_.running()) {
      lock.unlock();
      runTrial();
      lock.lock();
      continue;
    }
    serveCommands();
    reporter_.tick();
    lock.unlock();
    notifier_->wait_for_change(seen, kIdleWait);
    lock.lock();
  }
  lock.unlock();
  driver_->stop();
  reporter_.publish();
  node::deliverBeforeExit(participant_);
  spdlog::info("plant {}: {} ({} messages for other plants ignored)", plant_id_,
               core_.experimentDone() ? "experiment done" : "stopped", other_plant_);
  return 0;
}

void PlantNode::serveControl() {
  for (const ilc::TrialControl& c : control_.drain()) handleControl(c);
}

void PlantNode::serveCommands() {
  const std::size_t n = inbox_.takeAll(batch_);
  for (std::size_t i = 0; i < n; ++i) handleCommand(batch_[i].command, batch_[i].arrival_ns);
}

void PlantNode::handleControl(const ilc::TrialControl& c) {
  const ControlResult r = core_.onControl(c, node::monotonicNs());
  using Kind = ControlResult::Kind;
  if (!account(r.kind == Kind::kOtherPlant, r.rejection)) return;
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

void PlantNode::handleCommand(const ilc::ActuatorCommand& c, std::uint64_t arrival_ns) {
  const CommandResult r = core_.onCommand(c, arrival_ns);
  if (account(r.kind == CommandResult::Kind::kOtherPlant, r.rejection)) publish(r.out);
}

void PlantNode::stepOnCommand(const ilc::ActuatorCommand& c, std::uint64_t arrival_ns) {
  std::lock_guard<std::mutex> lock(core_mutex_);
  const bool was_running = core_.running();
  handleCommand(c, arrival_ns);
  if (core_.running() && core_.wantsSample()) publishSample(core_.nextSample(node::monotonicNs()));
  if (was_running && !core_.running()) notifier_->notify();  // the trial ended: the loop goes on
}

bool PlantNode::account(bool other_plant, const std::optional<protocol::Rejection>& rejection) {
  if (other_plant) {
    ++other_plant_;
    return false;
  }
  reporter_.countIn();
  if (rejection) reporter_.reject(*rejection);
  return true;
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
    last_sample_ = *r.sample;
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
  if (sensor_.matched() == 0 || command_.matched() == 0) {
    std::lock_guard<std::mutex> lock(core_mutex_);
    spdlog::warn("plant {}: trial {} starts with {} sensor readers and {} command writers matched",
                 plant_id_, core_.trial(), sensor_.matched(), command_.matched());
  }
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
  std::unique_lock<std::mutex> lock(core_mutex_);
  resent_ = 0;
  const std::int32_t trial = core_.trial();
  // The listener thread publishes sample t + 1 as it takes the command for t; this thread
  // publishes sample 0 and watches for progress (the index) at every wake-up.
  std::uint32_t seen_index = core_.index();
  auto progress_at = steady_clock::now();
  auto resend_at = progress_at + kResendAfter;
  while (core_.running()) {
    const std::uint64_t seen = notifier_->generation();
    if (abortOnStop()) break;
    serveControl();
    if (!core_.running()) break;
    if (core_.wantsSample()) {
      publishSample(core_.nextSample(node::monotonicNs()));
      continue;
    }
    const auto now = steady_clock::now();
    if (core_.index() != seen_index) {
      seen_index = core_.index();
      progress_at = now;
      resend_at = now + kResendAfter;
    }
    if (now >= progress_at + timeout) {
      publish(core_.commandTimeout(node::monotonicNs(), options_.command_timeout));
      break;
    }
    if (now >= resend_at && last_sample_ && last_sample_->index() == core_.index() &&
        last_sample_->stamp_ns() == core_.sampleStamp()) {
      sensor_.write(*last_sample_);  // the same sample: the same stamp, the same command
      reporter_.countOut();
      ++resent_;
      resend_at = now + kResendAfter;
    }
    reporter_.tick();
    lock.unlock();
    notifier_->wait_until_change(seen, std::min({progress_at + timeout, resend_at, now + kIdleWait}));
    lock.lock();
  }
  if (resent_ > 0)
    spdlog::warn("plant {}: trial {}: {} samples published again (no command within {} ms)",
                 plant_id_, trial, resent_, kResendAfter.count());
}

void PlantNode::runRealtime() {
  trial_timing_sent_ = false;
  timing_.startTrial(node::monotonicNs(), static_cast<std::size_t>(core_.trialSamples()) + 1);
  for (std::uint64_t t = 0; core_.running(); ++t) {
    sleepUntil(timing_.sampleDeadline(t));
    serveControl();
    if (!core_.running() || abortOnStop()) break;
    SampleResult r = core_.nextSample(node::monotonicNs());
    const std::uint64_t sent = node::monotonicNs();
    if (r.sample) {
      sensor_.write(*r.sample);
      reporter_.countOut();
    }
    const std::uint64_t apply = timing_.onSample(t, sent);
    if (!r.out.empty()) {  // sample N (or a failed read) ended the trial
      finishTrialTiming();
      publish(r.out);
      return;
    }

    sleepUntil(apply);
    // The commands that came in by the apply point go to the core; one for this index that
    // came later is a miss (it is not applied, whenever the loop thread got to look).
    std::optional<std::uint64_t> arrival;
    const std::size_t n = inbox_.takeAll(batch_);
    for (std::size_t i = 0; i < n; ++i) {
      const ilc::ActuatorCommand& c = batch_[i].command;
      const bool this_one = c.plant_id() == plant_id_ && c.trial() == core_.trial() &&
                            c.index() == core_.index() && core_.awaitingCommand();
      if (this_one && !arrival) arrival = batch_[i].arrival_ns;
      if (this_one && batch_[i].arrival_ns > apply) continue;
      if (c.plant_id() == plant_id_ && c.trial() == core_.trial() && c.index() < core_.index())
        timing_.onLateArrival(c.index(), batch_[i].arrival_ns);  // a miss, how late
      handleCommand(c, batch_[i].arrival_ns);
    }
    if (!core_.awaitingCommand()) break;  // ended by a driver failure
    const ApplyResult a = core_.applyPoint(node::monotonicNs());
    timing_.onApply(arrival, !a.missed);
    if (a.missed)
      spdlog::debug("plant {}: trial {} t = {}: no command by the apply point, held {} V",
                    plant_id_, core_.trial(), t, a.applied);
    if (!a.out.empty()) {
      finishTrialTiming();
      publish(a.out);
      return;
    }
    if (timing_.takeWindowDue()) publishDiagnostics(timing_.window(), false);
    reporter_.tick();
  }
  finishTrialTiming();
}

void PlantNode::publishDiagnostics(const LoopStats& st, bool trial_summary) {
  ilc::PlantDiagnostics d;
  d.plant_id(plant_id_);
  d.trial(core_.trial());
  d.trial_summary(trial_summary);
  d.period_ns(timing_.periodNs());
  d.budget_ns(timing_.budgetNs());
  d.first_ns(st.first_ns);
  d.last_ns(st.last_ns);
  d.samples(st.samples);
  d.answered(st.answered);
  d.rate_hz(st.rate_hz);
  d.latency_p50_ns(st.latency_p50_ns);
  d.latency_p90_ns(st.latency_p90_ns);
  d.latency_p99_ns(st.latency_p99_ns);
  d.latency_max_ns(st.latency_max_ns);
  d.misses(st.misses);
  d.longest_miss_run(st.longest_miss_run);
  d.late_samples(st.late_samples);
  d.wake_max_ns(st.wake_max_ns);
  if (diagnostics_.write(d)) reporter_.countOut();
}

// Once per realtime trial, before its PlantTrial when it completes: the whole trial's timing
// on flexarm/plant_diagnostics and in the log, and the per-sample CSV (--latency-log).
void PlantNode::finishTrialTiming() {
  if (trial_timing_sent_) return;
  trial_timing_sent_ = true;
  const LoopStats st = timing_.trial();
  overruns_ = st.late_samples;
  publishDiagnostics(st, true);
  spdlog::info(
      "plant {}: trial {} timing: {} samples at {:.1f} Hz, latency p50 {:.0f} us, p90 {:.0f} us, "
      "p99 {:.0f} us, max {:.0f} us, {} misses (longest run {}), {} late samples, latest "
      "wake-up {:.0f} us",
      plant_id_, core_.trial(), st.samples, st.rate_hz, us(st.latency_p50_ns),
      us(st.latency_p90_ns), us(st.latency_p99_ns), us(st.latency_max_ns), st.misses,
      st.longest_miss_run, st.late_samples, us(st.wake_max_ns));
  if (options_.latency_log.empty()) return;
  const bool fresh = !std::ifstream(options_.latency_log).good();
  std::ofstream out(options_.latency_log, std::ios::app);
  if (!out) {
    spdlog::error("plant {}: cannot write --latency-log {}", plant_id_, options_.latency_log);
    return;
  }
  if (fresh) out << "trial,index,published_ns,latency_ns,missed,wake_ns\n";
  const auto& lat = timing_.trialLatencies();
  const auto& wake = timing_.trialWakeLateness();
  const auto& miss = timing_.trialMisses();
  const auto& sent = timing_.trialPublished();
  for (std::size_t i = 0; i < lat.size(); ++i) {
    out << core_.trial() << ',' << i << ',' << sent[i] << ',';
    if (lat[i] == LoopTiming::kNoLatency)
      out << -1;
    else
      out << lat[i];
    out << ',' << (miss[i] ? 1 : 0) << ',' << wake[i] << '\n';
  }
}

int runPlant(const node::ServiceOptions& service, const PlantOptions& options) {
  options.validate();
  // Before the participant exists, so that Fast DDS's threads inherit the policy.
  if (options.clock == ClockMode::Realtime) node::enterRealtime(options.rt_priority, "plant");
  // This rig's own plant and noise seed (simulator.spread: the rigs of a lab differ).
  const SimulatorSettings rig = rigSettings(service.config.simulator, service.plant_id);
  if (service.config.simulator.spread > 0.0) {
    spdlog::info(
        "plant {}: simulator.spread {}: true plant Ja {:.6g} k {:.6g} b {:.6g} f {:.6g} "
        "ktau {:.6g}, seed {}",
        service.plant_id, service.config.simulator.spread, rig.plant.Ja, rig.plant.k, rig.plant.b,
        rig.plant.f, rig.plant.ktau, rig.seed);
  }
  auto driver = std::make_unique<SimulatedPlantDriver>(rig, service.config.sample_time);
  PlantNode node(service, options, std::move(driver));
  return node.run();
}

}  // namespace flexarm::plant
