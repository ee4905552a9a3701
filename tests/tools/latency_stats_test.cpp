// flexarm-bench-loop's arithmetic: percentiles of latencies and the plant's timing log.
#include "bench_loop/latency_stats.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace flexarm::bench {
namespace {

TEST(LatencyStats, SummarizesInMicrosecondsAndCountsTheLost) {
  // 1 .. 200 us and two lost replies: nearest rank over n = 200 gives p50 = 100 us (rank 100),
  // p90 = 180 us, p99 = 198 us; max = 200 us.
  std::vector<std::int64_t> ns;
  for (int i = 200; i >= 1; --i) ns.push_back(i * 1000);
  ns.push_back(-1);
  ns.push_back(-1);
  const LatencySummary s = summarize(ns);
  EXPECT_EQ(s.samples, 200u);
  EXPECT_EQ(s.lost, 2u);
  EXPECT_DOUBLE_EQ(s.p50_us, 100.0);
  EXPECT_DOUBLE_EQ(s.p90_us, 180.0);
  EXPECT_DOUBLE_EQ(s.p99_us, 198.0);
  EXPECT_DOUBLE_EQ(s.max_us, 200.0);
  EXPECT_EQ(summarize({}).samples, 0u);
}

TEST(LatencyStats, ReadsThePlantsLogTrialByTrial) {
  const auto path = std::filesystem::path(::testing::TempDir()) / "latency_stats_test.csv";
  std::ofstream(path) << "trial,index,published_ns,latency_ns,missed,wake_ns\n"
                         "0,0,1000,150000,0,20000\n"
                         "0,1,2000,-1,1,30000\n"   // never came
                         "0,2,3000,700000,1,10000\n"  // came after the apply point
                         "0,3,4000,-1,0,5000\n"   // sample N: no command
                         "1,0,9000,-1,1,90000\n"  // a new trial: the run restarts
                         "1,1,9500,120000,0,1000\n"
                         "1,2,9900,-1,0,1000\n";
  const LoopLog log = readLatencyLog(path.string());
  EXPECT_EQ(log.trials, 2u);
  EXPECT_EQ(log.commanded, 5u);
  EXPECT_EQ(log.misses, 3u);
  EXPECT_EQ(log.longest_miss_run, 2u);  // samples 1, 2 of trial 0; not across trials
  EXPECT_EQ(log.wake_max_ns, 90000u);
  const std::vector<std::int64_t> expected{150000, -1, 700000, -1, 120000};
  EXPECT_EQ(log.latency_ns, expected);
}

TEST(LatencyStats, ABadLineNamesTheFileAndTheLine) {
  const auto path = std::filesystem::path(::testing::TempDir()) / "latency_stats_bad.csv";
  std::ofstream(path) << "trial,index,published_ns,latency_ns,missed,wake_ns\n0,0,1000,x,0,0\n";
  try {
    readLatencyLog(path.string());
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("latency_stats_bad.csv:2"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(readLatencyLog("/nonexistent/latency.csv"), std::runtime_error);
}

}  // namespace
}  // namespace flexarm::bench
