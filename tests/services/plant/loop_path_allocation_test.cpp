// The realtime plant's per-sample path allocates nothing: PlantCore (realtime clock) over the
// simulated rig, LoopTiming and CommandInbox, driven as PlantNode::runRealtime drives them,
// with the global operator new counting while the trial runs. (The DDS write itself is Fast
// DDS's: its loop endpoints use preallocated pools, deploy/profiles/flexarm.xml.)
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "config/experiment_config.hpp"
#include "plant/command_inbox.hpp"
#include "plant/loop_timing.hpp"
#include "plant/plant_core.hpp"
#include "plant/plant_driver.hpp"
#include "protocol/trial_control.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace flexarm::plant {
namespace {

ilc::TrialControl control(ilc::TrialCommandKind kind, std::int32_t trial, std::uint32_t samples) {
  return protocol::trialControl(0, protocol::AttemptId{trial, 1}, kind, samples);
}

TEST(LoopPath, ARealtimeTrialAllocatesNothingPerSample) {
  const ExperimentConfig cfg = loadExperimentConfig(FLEXARM_SOURCE_DIR "/deploy/config/paper.yaml");
  const int N = cfg.trialSamples();  // 375
  SimulatedPlantDriver driver(cfg.simulator, cfg.sample_time);
  PlantCore core(PlantCoreSettings{0, N, ClockMode::Realtime}, driver);
  LoopTiming timing(cfg.sample_time, 0.5, 50);  // a diagnostics window every 50 samples
  CommandInbox inbox;
  CommandInbox::Batch batch;
  ASSERT_EQ(core.onControl(control(ilc::TRIAL_RESET, 0, N), 0).kind, ControlResult::Kind::kReset);
  ASSERT_EQ(core.onControl(control(ilc::TRIAL_START, 0, N), 0).kind, ControlResult::Kind::kStarted);
  const std::uint64_t t0 = 1'000'000'000;
  timing.startTrial(t0, static_cast<std::size_t>(N) + 1);

  std::uint32_t misses = 0;
  std::uint64_t windows = 0;
  g_counting = true;
  for (std::uint64_t t = 0; t < static_cast<std::uint64_t>(N); ++t) {
    const std::uint64_t due = timing.sampleDeadline(t);
    SampleResult r = core.nextSample(due + 10'000);
    ASSERT_TRUE(r.sample.has_value());
    const std::uint64_t apply = timing.onSample(t, due + 10'000);
    // The listener's part: every 7th command comes too late, the rest 150 us after the sample.
    ilc::ActuatorCommand c;
    c.plant_id(0);
    c.trial(0);
    c.attempt(1);
    c.index(static_cast<std::uint32_t>(t));
    c.u(0.1);
    c.sensor_stamp_ns(r.sample->stamp_ns());
    const bool late = t % 7 == 3;
    inbox.push(c, late ? apply + 1 : due + 160'000);
    // The loop's part at the apply point.
    std::optional<std::uint64_t> arrival;
    const std::size_t n = inbox.takeAll(batch);
    for (std::size_t i = 0; i < n; ++i) {
      if (!arrival) arrival = batch[i].arrival_ns;
      if (batch[i].arrival_ns > apply) continue;
      const CommandResult cr = core.onCommand(batch[i].command, batch[i].arrival_ns);
      ASSERT_EQ(cr.kind, CommandResult::Kind::kAccepted);
    }
    const ApplyResult a = core.applyPoint(apply);
    ASSERT_TRUE(a.out.empty());
    if (timing.onApply(arrival, !a.missed)) ++misses;
    if (timing.takeWindowDue()) {
      const LoopStats w = timing.window();
      windows += w.samples > 0;
    }
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0) << "allocations on the per-sample path";
  // The checks above ran: every 7th command missed, and the windows were computed.
  EXPECT_EQ(misses, static_cast<std::uint32_t>((N - 3 + 6) / 7));
  EXPECT_EQ(core.missedCommands(), misses);
  EXPECT_EQ(windows, static_cast<std::uint64_t>(N / 50));
  // Sample N ends the trial (its record and state are allocated then, off the loop path).
  SampleResult last = core.nextSample(timing.sampleDeadline(N));
  ASSERT_TRUE(last.out.trial.has_value());
  EXPECT_EQ(last.out.trial->missed_commands(), misses);
}

}  // namespace
}  // namespace flexarm::plant
