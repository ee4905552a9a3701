// The realtime clock at the report's rate (62.5 Hz): the same ILC experiment as lockstep, run
// by flexarm-run with the plant on absolute deadlines, reaches the same error ratios (within
// 10 %), and the supervisor prints the plant's loop timing after every trial. A realtime trial
// takes its 6 s of wall time, so this test takes about half a minute (label "realtime"). The
// plant's timing diagnostics are in the recorder's run.mcap.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <vector>

#include "cdr_sample.hpp"
#include "e2e_support.hpp"
#include "mcap_test_reader.hpp"

namespace fs = std::filesystem;

namespace {

using flexarm::e2e::RunResult;

RunResult runExperiment(const std::string& name, int domain, const std::string& extra) {
  return flexarm::e2e::runFlexarm("rt_e2e_" + name, domain, extra);
}

TEST(RealtimeE2E, ReachesTheLockstepRatiosAndPrintsTheTiming) {
  const RunResult lockstep = runExperiment("lockstep", 130, "--iterations 3 --skip-identify");
  ASSERT_EQ(lockstep.status, 0) << lockstep.output;
  const RunResult realtime =
      runExperiment("realtime", 131, "--iterations 3 --realtime --skip-identify");
  ASSERT_EQ(realtime.status, 0) << realtime.output;
  ASSERT_TRUE(realtime.summary.is_object()) << realtime.output;
  EXPECT_EQ(realtime.summary["clock"], "realtime");

  const auto& ls = lockstep.summary["trials"];
  const auto& rt = realtime.summary["trials"];
  ASSERT_EQ(ls.size(), 4u);
  ASSERT_EQ(rt.size(), 4u);
  // Learning brings max|e| down to a few % of trial 0 by trial 3 in both; the realtime run may
  // differ only where a command missed its apply point (the previous one was held).
  for (int k = 1; k <= 3; ++k) {
    const double a = rt[k]["ratio"].get<double>();
    const double b = ls[k]["ratio"].get<double>();
    EXPECT_NEAR(a / b, 1.0, 0.10) << "iteration " << k << ": realtime " << a << ", lockstep " << b;
  }
  // Trial 0 runs without ILC: its error is the LQG's alone, the same in both.
  EXPECT_NEAR(rt[0]["max_error_encoder"].get<double>() / ls[0]["max_error_encoder"].get<double>(),
              1.0, 0.10);

  // One timing line per trial, after its progress line, at the configured 62.5 Hz.
  const std::regex timing(
      R"(timing: (\d+) samples at ([0-9.]+) Hz; latency p50 \d+ us, p90 \d+ us, )"
      R"(p99 \d+ us, max \d+ us; (\d+) misses)");
  int lines = 0;
  for (std::sregex_iterator it(realtime.output.begin(), realtime.output.end(), timing), end;
       it != end; ++it) {
    ++lines;
    EXPECT_EQ(std::stoi((*it)[1]), 376);  // N + 1 samples of a 6 s trial at 16 ms
    EXPECT_NEAR(std::stod((*it)[2]), 62.5, 0.5);
  }
  EXPECT_EQ(lines, 4) << realtime.output;
  // Lockstep has no timing to report.
  EXPECT_EQ(lockstep.output.find("timing:"), std::string::npos) << lockstep.output;

  // The recorder keeps the plant's timing in run.mcap (run.db has no table for it): one
  // whole-trial summary per attempt of a trial. On a loaded machine a realtime attempt may be
  // aborted by the plant (seen: "no command for 2 samples in a row" at t = 335, under both
  // cores' load) and repeated: its summary, of the samples it reached, comes before the
  // repeat's. The last summary of each trial is its used attempt's, of all N + 1 samples.
  namespace mcap = flexarm::recorder::mcap_test;
  const mcap::ReadFile f =
      mcap::readMcap(mcap::readBytes((realtime.out / "run.mcap").string()), mcap::Mode::kComplete);
  std::uint16_t channel = 0;
  for (const auto& [id, ch] : f.channels)
    if (ch.topic == "flexarm/plant_diagnostics") channel = id;
  ASSERT_NE(channel, 0u);
  std::map<int, std::vector<std::uint32_t>> summaries;  // trial -> samples, in file order
  for (const mcap::ReadMessage& m : f.messages) {
    if (m.channel != channel) continue;
    const auto d = mcap::deserialize<ilc::PlantDiagnostics>(m.data);
    if (d.trial_summary()) summaries[d.trial()].push_back(d.samples());
  }
  flexarm::e2e::Db db(realtime.out / "run.db");
  ASSERT_EQ(summaries.size(), 4u);
  for (const auto& [trial, samples] : summaries) {
    const std::string k = std::to_string(trial);
    EXPECT_EQ(static_cast<double>(samples.size()),
              db.scalar("SELECT COUNT(*) FROM attempt WHERE plant_id = 0 AND trial = " + k))
        << "trial " << k << ": one summary per attempt";
    EXPECT_EQ(samples.back(), 376u) << "trial " << k << " (used attempt)";
    for (std::size_t a = 0; a + 1 < samples.size(); ++a)
      EXPECT_LT(samples[a], 376u) << "trial " << k << ", aborted attempt " << a + 1;
  }
}

}  // namespace
