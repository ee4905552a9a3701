// ProcessGroup: how a child ended (status or signal), stopAll sparing some by name, and what
// the processes of each name used.
#include "run/process_group.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <map>
#include <set>
#include <string>
#include <thread>

using flexarm::run::Exit;
using flexarm::run::ProcessGroup;
using flexarm::run::ProcessSpec;

namespace {

// Polls until every one of `names` has exited (at most 10 s); their exits by name.
std::map<std::string, Exit> waitFor(ProcessGroup& g, const std::set<std::string>& names) {
  std::map<std::string, Exit> out;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (out.size() < names.size() && std::chrono::steady_clock::now() < deadline) {
    for (const Exit& e : g.poll())
      if (names.count(e.name) > 0) out[e.name] = e;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return out;
}

}  // namespace

TEST(ProcessGroup, ExitStatusAndSignal) {
  ProcessGroup g;
  g.start(ProcessSpec{"two", {"/bin/sh", "-c", "exit 2"}, ""}, {});
  g.start(ProcessSpec{"killed", {"/bin/sh", "-c", "kill -9 $$"}, ""}, {});
  const std::map<std::string, Exit> exits = waitFor(g, {"two", "killed"});
  ASSERT_EQ(exits.size(), 2u);
  EXPECT_EQ(exits.at("two").code, 2);
  EXPECT_EQ(exits.at("two").signal, 0);
  EXPECT_EQ(exits.at("killed").code, 128 + 9);
  EXPECT_EQ(exits.at("killed").signal, 9);
}

TEST(ProcessGroup, StopAllSparesTheNamedOnesThenStopsThem) {
  ProcessGroup g;
  g.start(ProcessSpec{"recorder", {"/bin/sleep", "30"}, ""}, {});
  g.start(ProcessSpec{"learner", {"/bin/sleep", "30"}, ""}, {});
  // sh ignoring SIGTERM: SIGKILL after the grace period.
  g.start(
      ProcessSpec{"stubborn", {"/bin/sh", "-c", "trap '' TERM; while :; do sleep 0.05; done"}, ""},
      {});
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the trap is set
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<Exit> first = g.stopAll(std::chrono::milliseconds(500), {"recorder"});
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(first.size(), 2u);
  for (const Exit& e : first) {
    EXPECT_NE(e.name, "recorder");
    EXPECT_EQ(e.signal, e.name == "stubborn" ? 9 : 15) << e.name;
  }
  EXPECT_GE(took, 0.5);  // waited the grace period for the stubborn one
  EXPECT_LT(took, 5.0);
  EXPECT_TRUE(g.running("recorder"));
  EXPECT_EQ(g.runningCount(), 1u);
  const std::vector<Exit> last = g.stopAll(std::chrono::milliseconds(2000));
  ASSERT_EQ(last.size(), 1u);
  EXPECT_EQ(last[0].name, "recorder");
  EXPECT_EQ(last[0].signal, 15);
  EXPECT_EQ(g.runningCount(), 0u);
}

// The CPU time and peak RSS of what exited, per name, summed (CPU) and maximised (RSS) over
// its runs: an awk loop of 2e7 additions (about 0.5 s of CPU on this 2-core machine; a loaded
// machine adds wall time, not CPU time), a python that builds a 40 MiB string. Bounds: the
// loop takes at least 0.1 s of CPU; the string makes a peak above 40 MiB, the shell stays
// below 20 MiB.
TEST(ProcessGroup, UsageSumsTheCpuTimeAndKeepsThePeakResidentSetOfEachName) {
  ProcessGroup g;
  g.start(
      ProcessSpec{"spinner", {"/usr/bin/awk", "BEGIN { for (i = 0; i < 2e7; i++) s += i }"}, ""},
      {});
  g.start(ProcessSpec{"big", {"/usr/bin/python3", "-c", "b = b'x' * (40 << 20)"}, ""}, {});
  ASSERT_EQ(waitFor(g, {"spinner", "big"}).size(), 2u);
  g.start(ProcessSpec{"spinner", {"/bin/sh", "-c", "exit 0"}, ""}, {});  // a second run
  ASSERT_EQ(waitFor(g, {"spinner"}).size(), 1u);
  const auto& u = g.usage();
  ASSERT_EQ(u.count("spinner"), 1u);
  ASSERT_EQ(u.count("big"), 1u);
  EXPECT_EQ(u.at("spinner").runs, 2);
  EXPECT_EQ(u.at("big").runs, 1);
  EXPECT_GE(u.at("spinner").cpu_s, 0.1);
  EXPECT_LT(u.at("spinner").max_rss_kb, 20 * 1024);
  EXPECT_GT(u.at("big").max_rss_kb, 40 * 1024);
}
