// LoopTiming driven by a fake clock: every time below is a made-up CLOCK_MONOTONIC value, so
// the schedule, the miss rule and the statistics are checked exactly, without sleeping.
#include "plant/loop_timing.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <vector>

namespace flexarm::plant {
namespace {

constexpr std::uint64_t kT0 = 5'000'000'000ull;  // an arbitrary start on the monotonic clock
constexpr std::uint64_t kUs = 1000;

TEST(LoopTiming, DeadlinesAreAbsoluteAndDoNotDrift) {
  // T = 1/3000 s is no whole number of ns (333333.33 ns). Adding a rounded period would drift
  // by 1/3 ns per period, 3.6 ms after an hour; d(t) = t0 + round(t T) stays exact.
  LoopTiming timing(1.0 / 3000.0, 0.5, 100);
  timing.startTrial(kT0, 10);
  EXPECT_EQ(timing.sampleDeadline(0), kT0);
  EXPECT_EQ(timing.sampleDeadline(3), kT0 + 1'000'000);  // 3 periods = 1 ms exactly
  const std::uint64_t hour = 3000ull * 3600ull;          // samples in an hour
  EXPECT_EQ(timing.sampleDeadline(hour), kT0 + 3600ull * 1'000'000'000ull);

  // T = 1e-4 s (the smallest sample time the config accepts): 100 us, exact.
  LoopTiming fast(1e-4, 0.5, 100);
  fast.startTrial(kT0, 10);
  EXPECT_EQ(fast.periodNs(), 100'000u);
  EXPECT_EQ(fast.budgetNs(), 50'000u);
  EXPECT_EQ(fast.sampleDeadline(60'000), kT0 + 6'000'000'000ull);  // a 6 s trial
}

TEST(LoopTiming, ALateWakeUpShiftsOnlyThatSamplesApplyPoint) {
  LoopTiming timing(1e-3, 0.5, 100);  // T = 1 ms, budget 500 us
  timing.startTrial(kT0, 10);
  // On time (+20 us wake-up jitter): a(0) = d(0) + 20 us + 500 us.
  EXPECT_EQ(timing.onSample(0, kT0 + 20 * kUs), kT0 + 520 * kUs);
  timing.onApply(kT0 + 100 * kUs);
  // Sample 1 published 3 ms late (a VM scheduling spike): a(1) = s(1) + B.
  const std::uint64_t late = timing.sampleDeadline(1) + 3000 * kUs;
  EXPECT_EQ(timing.onSample(1, late), late + 500 * kUs);
  timing.onApply(late + 80 * kUs);
  // The grid is untouched: d(2) = t0 + 2 ms.
  EXPECT_EQ(timing.sampleDeadline(2), kT0 + 2000 * kUs);
  // Published early (cannot happen with clock_nanosleep, but a(t) never precedes d(t) + B).
  EXPECT_EQ(timing.onSample(2, kT0 + 1990 * kUs), kT0 + 2500 * kUs);
  timing.onApply(std::nullopt);

  const LoopStats s = timing.trial();
  EXPECT_EQ(s.samples, 3u);
  EXPECT_EQ(s.late_samples, 1u);  // only sample 1 woke after d(t) + B
  EXPECT_EQ(s.wake_max_ns, 3000 * kUs);
  EXPECT_EQ(s.misses, 1u);  // sample 2: no command
}

TEST(LoopTiming, AMissIsACommandNotThereByTheApplyPoint) {
  LoopTiming timing(1e-3, 0.5, 100);
  timing.startTrial(kT0, 10);
  std::uint64_t apply = timing.onSample(0, kT0);
  EXPECT_FALSE(timing.onApply(apply));  // exactly at the apply point: in time
  apply = timing.onSample(1, timing.sampleDeadline(1));
  EXPECT_TRUE(timing.onApply(apply + 1));  // 1 ns after it: a miss
  timing.onSample(2, timing.sampleDeadline(2));
  EXPECT_TRUE(timing.onApply(std::nullopt));  // never came
  apply = timing.onSample(3, timing.sampleDeadline(3));
  EXPECT_TRUE(timing.onApply(apply - 1, /*held=*/false));  // came, but nothing was applied
  EXPECT_FALSE(timing.onApply(apply - 1));                 // no sample pending: not counted

  const std::vector<bool> expected{false, true, true, true};
  EXPECT_EQ(timing.trialMisses(), expected);
  // Latency is known for the samples whose command came (0, 1, 3), late or not.
  EXPECT_EQ(timing.trialLatencies()[0], 500 * kUs);
  EXPECT_EQ(timing.trialLatencies()[1], 500 * kUs + 1);
  EXPECT_EQ(timing.trialLatencies()[2], LoopTiming::kNoLatency);
  EXPECT_EQ(timing.trial().answered, 3u);
}

TEST(LoopTiming, ACommandThatCameAfterItsApplyPointStillGetsItsLatency) {
  LoopTiming timing(1e-3, 0.5, 100);
  timing.startTrial(kT0, 10);
  timing.onSample(0, kT0);
  EXPECT_TRUE(timing.onApply(std::nullopt));  // not there at the apply point
  timing.onSample(1, timing.sampleDeadline(1));
  timing.onLateArrival(0, kT0 + 1200 * kUs);  // found in the next period: 1.2 ms
  timing.onLateArrival(0, kT0 + 1900 * kUs);  // a duplicate: the first arrival counts
  timing.onLateArrival(1, kT0 + 1100 * kUs);  // not a miss (yet): ignored
  timing.onLateArrival(7, kT0);               // never published: ignored
  EXPECT_FALSE(timing.onApply(timing.sampleDeadline(1) + 100 * kUs));
  EXPECT_EQ(timing.trialLatencies()[0], 1200 * kUs);
  EXPECT_EQ(timing.trialLatencies()[1], 100 * kUs);
  const LoopStats s = timing.trial();
  EXPECT_EQ(s.misses, 1u);  // still a miss
  EXPECT_EQ(s.answered, 2u);
  EXPECT_EQ(s.latency_max_ns, 1200 * kUs);
}

TEST(LoopTiming, CountsTheLongestRunOfConsecutiveMisses) {
  LoopTiming timing(1e-3, 0.5, 100);
  timing.startTrial(kT0, 20);
  // ok, miss, ok, miss, miss, miss, ok, miss
  const bool pattern[] = {false, true, false, true, true, true, false, true};
  std::uint64_t t = 0;
  for (bool miss : pattern) {
    const std::uint64_t apply = timing.onSample(t, timing.sampleDeadline(t));
    timing.onApply(miss ? std::optional<std::uint64_t>{} : apply - 100 * kUs);
    ++t;
  }
  const LoopStats s = timing.trial();
  EXPECT_EQ(s.misses, 5u);
  EXPECT_EQ(s.longest_miss_run, 3u);
}

TEST(LoopTiming, PercentilesAreNearestRank) {
  // Latencies 1, 2, .., 100 us (shuffled): nearest rank ceil(p n / 100) of n = 100 gives
  // p50 = 50 us, p90 = 90 us, p99 = 99 us; max = 100 us.
  LoopTiming timing(1e-3, 0.5, 1000);
  timing.startTrial(kT0, 200);
  for (std::uint64_t t = 0; t < 100; ++t) {
    const std::uint64_t s = timing.sampleDeadline(t);
    timing.onSample(t, s);
    timing.onApply(s + ((t * 37) % 100 + 1) * kUs);  // 37 is prime to 100: a permutation
  }
  const LoopStats st = timing.trial();
  EXPECT_EQ(st.answered, 100u);
  EXPECT_EQ(st.latency_p50_ns, 50 * kUs);
  EXPECT_EQ(st.latency_p90_ns, 90 * kUs);
  EXPECT_EQ(st.latency_p99_ns, 99 * kUs);
  EXPECT_EQ(st.latency_max_ns, 100 * kUs);
  // 100 samples 1 ms apart: 99 periods in 99 ms, 1000 Hz.
  EXPECT_DOUBLE_EQ(st.rate_hz, 1000.0);

  std::vector<std::uint64_t> one{7};
  EXPECT_EQ(nearestRankPercentile(one, 99.0), 7u);
  std::vector<std::uint64_t> none;
  EXPECT_EQ(nearestRankPercentile(none, 50.0), 0u);
}

TEST(LoopTiming, TheWindowCoversTheLastWindowSamples) {
  LoopTiming timing(1e-3, 0.5, 10);
  timing.startTrial(kT0, 100);
  std::vector<std::uint64_t> due_at;
  for (std::uint64_t t = 0; t < 25; ++t) {
    const std::uint64_t s = timing.sampleDeadline(t);
    timing.onSample(t, s);
    // Samples 0 .. 14 answered in 100 us; 15 .. 24 in 200 us, with one miss at 20.
    if (t == 20)
      timing.onApply(std::nullopt);
    else
      timing.onApply(s + (t < 15 ? 100 : 200) * kUs);
    if (timing.takeWindowDue()) due_at.push_back(t);
  }
  EXPECT_EQ(due_at, (std::vector<std::uint64_t>{9, 19}));
  const LoopStats w = timing.window();  // samples 15 .. 24
  EXPECT_EQ(w.samples, 10u);
  EXPECT_EQ(w.first_ns, timing.sampleDeadline(15));
  EXPECT_EQ(w.last_ns, timing.sampleDeadline(24));
  EXPECT_EQ(w.answered, 9u);
  EXPECT_EQ(w.misses, 1u);
  EXPECT_EQ(w.latency_p50_ns, 200 * kUs);
  EXPECT_EQ(timing.trial().samples, 25u);
  EXPECT_EQ(timing.trial().latency_p50_ns, 100 * kUs);  // 15 of 24 answered took 100 us
}

TEST(LoopTiming, StartTrialClearsAndBoundsTheRecord) {
  LoopTiming timing(1e-3, 0.25, 10);
  EXPECT_EQ(timing.budgetNs(), 250 * kUs);
  timing.startTrial(kT0, 3);
  for (std::uint64_t t = 0; t < 5; ++t) {  // two more than the trial holds: not recorded
    timing.onSample(t, timing.sampleDeadline(t));
    timing.onApply(std::nullopt);
  }
  EXPECT_EQ(timing.trialLatencies().size(), 3u);
  EXPECT_EQ(timing.trial().misses, 3u);
  timing.startTrial(kT0 + 10'000'000, 3);
  EXPECT_EQ(timing.trial().samples, 0u);
  EXPECT_EQ(timing.trial().rate_hz, 0.0);
  EXPECT_EQ(timing.sampleDeadline(0), kT0 + 10'000'000);
}

TEST(LoopTiming, RejectsBadSettings) {
  EXPECT_THROW(LoopTiming(0.0, 0.5, 10), std::invalid_argument);
  EXPECT_THROW(LoopTiming(-1e-3, 0.5, 10), std::invalid_argument);
  EXPECT_THROW(LoopTiming(1e-3, 0.0, 10), std::invalid_argument);
  EXPECT_THROW(LoopTiming(1e-3, 1.0, 10), std::invalid_argument);
  EXPECT_THROW(LoopTiming(1e-3, 0.5, 0), std::invalid_argument);
  try {
    LoopTiming(1e-3, 1.5, 10);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("1.5"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace flexarm::plant
