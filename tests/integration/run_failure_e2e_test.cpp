// A run that cannot go on ends: flexarm-run stops the experiment within seconds when a service
// fails for good, names it with how it ended and its last error line, exits with status 3, and
// leaves what the recorder stored intact (summary.json: completed false, `failure`).
//   a learner refusing its command line (status 2: not restarted)
//   a learner failing at every start (status 1) until its restarts are used up
//   a learner killed mid-run with --max-restarts 0
//   the supervisor giving up (every trial aborted by the plant)
// and a run whose terminal closes (SIGHUP to flexarm-run) stops as Ctrl-C stops it.
// The faults are made with --service-args (extra arguments for one service) and SIGKILL.
// Domains 220-224.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <iostream>
#include <string>

#include "e2e_support.hpp"

namespace fs = std::filesystem;
using flexarm::e2e::Db;
using flexarm::e2e::runFlexarm;
using flexarm::e2e::RunResult;

namespace {

constexpr int kServiceFailed = 3;  // flexarm-run's exit status for a run stopped by a service
constexpr int kN = 375;            // samples of the paper trial after t = 0

// The pattern of this run's flexarm-`service` processes (the binary path and the domain id).
std::string processPattern(const std::string& service, int domain) {
  return "'^" FLEXARM_BIN_DIR "/flexarm-" + service + " .*--domain " + std::to_string(domain) +
         " '";
}

// pkill's exit status (0: a process was signalled).
int signalService(const std::string& service, int domain, const char* sig) {
  return std::system(
      (std::string("pkill -") + sig + " -f " + processPattern(service, domain)).c_str());
}

// True when no flexarm service of the domain runs any more.
bool nothingLeft(int domain) {
  return std::system(("pgrep -f " + processPattern("[a-z]*", domain) + " >/dev/null").c_str()) != 0;
}

// The run's database is intact, and every trial it holds is complete.
void expectStoredIntact(const RunResult& r) {
  ASSERT_TRUE(fs::exists(r.out / "run.db")) << r.output;
  Db db(r.out / "run.db");
  EXPECT_EQ(db.text("PRAGMA integrity_check"), "ok");
  const int trials = static_cast<int>(db.scalar("SELECT COUNT(*) FROM trial WHERE plant_id = 0"));
  for (int k = 0; k < trials; ++k) {
    SCOPED_TRACE("trial " + std::to_string(k));
    const std::string w = " WHERE plant_id = 0 AND trial = " + std::to_string(k);
    EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM sensor" + w), kN + 1);
    EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM applied_input" + w), kN);
  }
}

}  // namespace

// Status 2 means a bad command line or config: flexarm-run does not restart it, it stops the
// run at once. Bound: 20 s (about 2 s measured: the other services' shutdown).
TEST(RunFailureE2E, LearnerRefusingItsCommandLineStopsTheRunAtOnce) {
  constexpr int kDomain = 221;
  const RunResult r = runFlexarm("run_failure_bad_flag", kDomain,
                                 "--skip-identify --iterations 3 --service-args "
                                 "'learner=--no-such-flag'",
                                 120);
  EXPECT_EQ(r.status, kServiceFailed) << r.output;
  EXPECT_LT(r.seconds, 20.0) << r.output;
  EXPECT_NE(r.output.find("flexarm-run: learner cannot go on (exit status 2; a bad command line"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("its last error: The following argument was not expected: "
                          "--no-such-flag"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(r.output.find("restarted learner"), std::string::npos) << r.output;
  ASSERT_TRUE(r.summary.is_object()) << r.output;
  EXPECT_FALSE(r.summary["completed"].get<bool>());
  EXPECT_EQ(r.summary["restarts"], 0);
  const auto& f = r.summary["failure"];
  ASSERT_TRUE(f.is_object()) << r.summary.dump(2);
  EXPECT_EQ(f["service"], "learner");
  EXPECT_EQ(f["exit"], 2);
  EXPECT_TRUE(f["signal"].is_null());
  EXPECT_EQ(f["last_error"], "The following argument was not expected: --no-such-flag");
  EXPECT_EQ(f["log"], (r.out / "logs" / "learner.log").string());
  expectStoredIntact(r);
  EXPECT_TRUE(nothingLeft(kDomain));
}

// A failure at every start (here: a security directory that does not exist, status 1) is
// restarted --max-restarts times, then the run stops. Bound: 20 s.
TEST(RunFailureE2E, LearnerFailingAtEveryStartUsesUpItsRestartsThenTheRunStops) {
  constexpr int kDomain = 222;
  const RunResult r = runFlexarm("run_failure_restarts", kDomain,
                                 "--skip-identify --iterations 3 --max-restarts 2 --service-args "
                                 "'learner=--security-dir /nonexistent/flexarm-security'",
                                 120);
  EXPECT_EQ(r.status, kServiceFailed) << r.output;
  EXPECT_LT(r.seconds, 20.0) << r.output;
  EXPECT_NE(r.output.find("restarted learner (restart 2 of at most 2)"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("flexarm-run: learner cannot go on (exit status 1; restarts used up "
                          "(2 of 2))"),
            std::string::npos)
      << r.output;
  ASSERT_TRUE(r.summary.is_object()) << r.output;
  EXPECT_FALSE(r.summary["completed"].get<bool>());
  EXPECT_EQ(r.summary["restarts"], 2);
  EXPECT_EQ(r.summary["restart_log"].size(), 2u);
  const auto& f = r.summary["failure"];
  ASSERT_TRUE(f.is_object()) << r.summary.dump(2);
  EXPECT_EQ(f["service"], "learner");
  EXPECT_EQ(f["exit"], 1);
  const std::string last = f["last_error"].get<std::string>();
  EXPECT_NE(last.find(" critical learner failed: security: "), std::string::npos) << last;
  EXPECT_NE(last.find("/nonexistent/flexarm-security"), std::string::npos) << last;
  EXPECT_NE(r.output.find("its last error: " + last), std::string::npos) << r.output;
  expectStoredIntact(r);
  EXPECT_TRUE(nothingLeft(kDomain));
}

// The learner killed after trial 3 with no restarts allowed: before, the supervisor held ("no
// status from learner") until --timeout; now the run ends within seconds. Bound: 10 s from the
// kill to flexarm-run's exit (the stop takes the services' 3 s wait for acknowledgements).
TEST(RunFailureE2E, LearnerKilledWithoutRestartsEndsTheRunWithinSeconds) {
  constexpr int kDomain = 223;
  bool killed = false;
  double killed_at = -1.0;
  const auto t0 = std::chrono::steady_clock::now();
  const RunResult r = runFlexarm(
      "run_failure_killed", kDomain,
      "--skip-identify --iterations 20 --max-restarts 0 --timeout 120", 180,
      [&](const std::string& line) {
        if (killed || line.rfind("trial 3 of ", 0) != 0) return;
        killed = signalService("learner", kDomain, "KILL") == 0;
        killed_at = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      });
  ASSERT_TRUE(killed) << r.output;
  const double ended_after_kill = r.seconds - killed_at;
  std::cout << "killed at " << killed_at << " s, flexarm-run ended " << ended_after_kill
            << " s later\n";
  EXPECT_LT(ended_after_kill, 10.0) << r.output;
  EXPECT_EQ(r.status, kServiceFailed) << r.output;
  EXPECT_NE(r.output.find("flexarm-run: learner cannot go on (signal 9 (SIGKILL); no restarts "
                          "(--max-restarts 0))"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("its last error: "), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("no result after"), std::string::npos) << r.output;
  ASSERT_TRUE(r.summary.is_object()) << r.output;
  EXPECT_FALSE(r.summary["completed"].get<bool>());
  const auto& f = r.summary["failure"];
  ASSERT_TRUE(f.is_object()) << r.summary.dump(2);
  EXPECT_EQ(f["service"], "learner");
  EXPECT_EQ(f["exit"], 128 + 9);
  EXPECT_EQ(f["signal"], "SIGKILL");
  EXPECT_FALSE(f["last_error"].get<std::string>().empty());
  // Trials 0 .. 3 were done when it was killed; not all 21.
  const std::size_t stored = r.summary["trials"].size();
  EXPECT_GE(stored, 4u) << r.output;
  EXPECT_LT(stored, 21u) << r.output;
  expectStoredIntact(r);
  EXPECT_TRUE(nothingLeft(kDomain));
}

// The supervisor gives up (a plant whose command timeout is 1 us aborts every trial; one
// repeat allowed): the run ends with the supervisor's reason. Bound: 30 s.
TEST(RunFailureE2E, SupervisorGivingUpEndsTheRunWithItsReason) {
  constexpr int kDomain = 224;
  const RunResult r = runFlexarm("run_failure_supervisor", kDomain,
                                 "--skip-identify --iterations 3 "
                                 "--service-args 'plant=--command-timeout 0.000001' "
                                 "--service-args 'supervisor=--max-repeats 1'",
                                 120);
  EXPECT_EQ(r.status, kServiceFailed) << r.output;
  EXPECT_LT(r.seconds, 30.0) << r.output;
  ASSERT_TRUE(r.summary.is_object()) << r.output;
  EXPECT_FALSE(r.summary["completed"].get<bool>());
  const auto& f = r.summary["failure"];
  ASSERT_TRUE(f.is_object()) << r.summary.dump(2);
  EXPECT_EQ(f["service"], "supervisor");
  EXPECT_EQ(f["exit"], 1);
  const std::string last = f["last_error"].get<std::string>();
  EXPECT_EQ(last.rfind("giving up: trial 0: aborted by the plant", 0), 0u) << last;
  EXPECT_NE(r.output.find("flexarm-run: supervisor cannot go on (exit status 1; the experiment "
                          "failed: it gave up) at "),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("its last error: " + last), std::string::npos) << r.output;
  // The supervisor's own output still reaches the terminal.
  EXPECT_NE(r.output.find("\n" + last + "\n"), std::string::npos) << r.output;
  EXPECT_EQ(r.summary["trials"].size(), 0u);
  expectStoredIntact(r);
  EXPECT_TRUE(nothingLeft(kDomain));
}

// A closed terminal (or ssh session) sends flexarm-run SIGHUP: it stops the experiment as
// Ctrl-C does (every service stopped, the recorder last), exits 130, and what was stored is
// intact. Bound: 20 s from the signal.
TEST(RunFailureE2E, AClosedTerminalStopsTheRunAsCtrlCDoes) {
  constexpr int kDomain = 220;
  bool hung_up = false;
  double hung_up_at = -1.0;
  const auto t0 = std::chrono::steady_clock::now();
  const std::string run_pattern =
      "'^" FLEXARM_BIN_DIR "/flexarm-run .*--domain " + std::to_string(kDomain) + " '";
  const RunResult r = runFlexarm(
      "run_failure_hangup", kDomain, "--skip-identify --iterations 20 --timeout 120", 180,
      [&](const std::string& line) {
        if (hung_up || line.rfind("trial 2 of ", 0) != 0) return;
        hung_up = std::system(("pkill -HUP -f " + run_pattern).c_str()) == 0;
        hung_up_at = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      });
  ASSERT_TRUE(hung_up) << r.output;
  EXPECT_LT(r.seconds - hung_up_at, 20.0) << r.output;
  EXPECT_EQ(r.status, 130) << r.output;
  ASSERT_TRUE(r.summary.is_object()) << r.output;
  EXPECT_FALSE(r.summary["completed"].get<bool>());
  EXPECT_LT(r.summary["trials"].size(), 21u) << r.output;
  expectStoredIntact(r);
  EXPECT_TRUE(nothingLeft(kDomain));
}
