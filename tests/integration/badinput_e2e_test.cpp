// Bad input end to end: flexarm-inject publishes malformed messages on every topic while
// flexarm-run runs the experiment; the run must end with the result of an undisturbed run,
// every service must have counted what it rejected, and its log must name the field and the
// value. Domains 180 (undisturbed) and 181 (with the injector).
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "e2e_support.hpp"

namespace fs = std::filesystem;

namespace {

constexpr int kIterations = 5;

using flexarm::e2e::Db;
using flexarm::e2e::readFile;
using flexarm::e2e::RunResult;

// paper.yaml with a stale timeout of 5 s: on a loaded machine a lockstep sample can take more
// than the default 0.1 s. The plant never applies the controller's stale 0 V and the recorder
// does not store it, but its rejection would be counted and logged in one run and not in the
// other; this keeps the two runs' logs about bad input only.
std::string config() {
  static const std::string path = [] {
    std::ifstream in(FLEXARM_SOURCE_DIR "/deploy/config/paper.yaml");
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string text = std::regex_replace(ss.str(), std::regex("stale_timeout: 0\\.1"),
                                                "stale_timeout: 5.0");
    EXPECT_NE(text, ss.str()) << "stale_timeout: 0.1 not found in paper.yaml";
    const fs::path p = fs::path(::testing::TempDir()) / "flexarm_badinput.yaml";
    std::ofstream(p) << text;
    return p.string();
  }();
  return path;
}

// Both runs wait 4 s between "all services up" and trial 0 (--start-delay): a lockstep run of
// 5 trials takes half a second, and a discovery message between the injector and one service
// that is lost is repaired only at Fast DDS's 3 s heartbeat; without the wait that service
// would, in some runs, never see the injector at all.
RunResult runExperiment(const std::string& name, int domain) {
  return flexarm::e2e::runFlexarm("badinput_" + name, domain,
                                  "--config " + config() +
                                      " --skip-identify --start-delay 4 --iterations " +
                                      std::to_string(kIterations),
                                  300);
}

// flexarm-inject on `domain`, its output in `log`; returns its pid.
pid_t startInjector(int domain, const fs::path& report, const fs::path& log) {
  const pid_t pid = fork();
  if (pid != 0) return pid;
  const std::string d = std::to_string(domain);
  const std::string rep = report.string();
  FILE* f = std::fopen(log.c_str(), "w");
  if (f) {
    dup2(fileno(f), 1);
    dup2(fileno(f), 2);
  }
  execl(FLEXARM_BIN_DIR "/flexarm-inject", "flexarm-inject", "--domain", d.c_str(), "--profile",
        FLEXARM_SOURCE_DIR "/deploy/profiles/flexarm.xml", "--participant-profile",
        "flexarm_participant_loopback", "--timeout", "300", "--report", rep.c_str(),
        static_cast<char*>(nullptr));
  _exit(127);
}

// Waits up to `seconds` for `pid` (it stops by itself on EXPERIMENT_DONE), then asks it to stop
// with SIGTERM (it writes its report and exits 0) and after 10 s more kills it. Returns its exit
// status (-1: killed).
int waitFor(pid_t pid, double seconds) {
  int status = 0;
  for (const int signal : {SIGTERM, SIGKILL}) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < until) {
      if (waitpid(pid, &status, WNOHANG) == pid)
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    kill(pid, signal);
    seconds = 10.0;
  }
  waitpid(pid, &status, 0);
  return -1;
}



// "rejected <topic>: <field> = <value>: <why>", as node::StatusReporter logs it.
const std::regex kRejectionLine(R"(rejected \S+: \S+ = \S+: \S)");

TEST(BadInputE2E, MalformedMessagesOnEveryTopicChangeNothing) {
  const RunResult clean = runExperiment("clean", 180);
  ASSERT_EQ(clean.status, 0) << clean.output;

  const fs::path work = fs::path(::testing::TempDir()) / "flexarm_badinput_injector";
  fs::create_directories(work);
  const fs::path report_path = work / "inject.json";
  fs::remove(report_path);
  const pid_t injector = startInjector(181, report_path, work / "inject.log");
  ASSERT_GT(injector, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // discovery
  const RunResult bad = runExperiment("injected", 181);
  const int injector_status = waitFor(injector, 10.0);
  ASSERT_EQ(bad.status, 0) << bad.output << "\ninjector:\n" << readFile(work / "inject.log");
  EXPECT_EQ(injector_status, 0) << readFile(work / "inject.log");

  // The injector really injected, on every topic, and the IDL bound refused what is longer.
  std::ifstream rin(report_path);
  ASSERT_TRUE(rin) << readFile(work / "inject.log");
  const nlohmann::json report = nlohmann::json::parse(rin);
  EXPECT_GT(report["rounds"].get<int>(), kIterations) << report.dump(2);
  for (const char* topic :
       {"flexarm/sensor", "flexarm/command", "flexarm/arm_estimate", "flexarm/ilc_input",
        "flexarm/plant_trial", "flexarm/estimate_trial", "flexarm/command_trial",
        "flexarm/trial_control",
        "flexarm/trial_state", "flexarm/status"}) {
    EXPECT_TRUE(report["published"].contains(topic)) << topic << "\n" << report.dump(2);
  }
  EXPECT_TRUE(report["published"]["flexarm/ilc_input"].contains("oversized")) << report.dump(2);
  EXPECT_GT(report["refused_by_writer"].get<int>(), 0) << report.dump(2);

  // Same learning result as the undisturbed run. Lockstep makes the run deterministic (same
  // seed, same samples, same order of operations), so the trial metrics must agree exactly;
  // 1e-12 relative allows only for printing and reading back through JSON.
  ASSERT_TRUE(bad.summary.is_object()) << bad.output;
  EXPECT_TRUE(bad.summary["completed"].get<bool>());
  EXPECT_EQ(bad.summary["restarts"], clean.summary["restarts"]);
  const auto& got = bad.summary["trials"];
  const auto& want = clean.summary["trials"];
  ASSERT_EQ(got.size(), static_cast<std::size_t>(kIterations + 1));
  ASSERT_EQ(want.size(), got.size());
  for (std::size_t k = 0; k < got.size(); ++k) {
    for (const char* key : {"max_error_encoder", "max_error_estimate", "rms_error_encoder",
                            "rms_error_estimate", "ratio"}) {
      const double a = got[k][key].get<double>(), b = want[k][key].get<double>();
      EXPECT_NEAR(a, b, 1e-12 * std::abs(b)) << "trial " << k << " " << key;
    }
  }
  EXPECT_NEAR(bad.summary["final_ratio"].get<double>(), clean.summary["final_ratio"].get<double>(),
              1e-12);

  // Nothing lost, nothing foreign stored: every sample and every command of every trial, with
  // the numbers of the undisturbed run to the last bit (the trial records fill what the live
  // streams did not deliver).
  Db db(bad.out / "run.db");
  Db ref(clean.out / "run.db");
  db.scalar("ATTACH DATABASE '" + (clean.out / "run.db").string() + "' AS ref");
  for (int k = 0; k <= kIterations; ++k) {
    SCOPED_TRACE("trial " + std::to_string(k));
    const std::string w = " WHERE plant_id = 0 AND trial = " + std::to_string(k) + " AND " +
                          flexarm::e2e::usedAttempt();
    EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM sensor" + w), 376);
    EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM estimate" + w), 376);
    EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM applied_input" + w), 375);
    EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM command" + w), 375);
  }
  const std::string key = " USING (plant_id, trial, idx) WHERE a.plant_id = 0 AND a.trial >= 0 AND " +
                          flexarm::e2e::usedAttempt("a") + " AND " +
                          flexarm::e2e::usedAttempt("b", "ref") + " AND (";
  EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM main.sensor a JOIN ref.sensor b" + key +
                      "a.theta_m <> b.theta_m OR a.arm_acc <> b.arm_acc OR "
                      "a.theta_a_encoder <> b.theta_a_encoder)"),
            0);
  EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM main.estimate a JOIN ref.estimate b" + key +
                      "a.theta_a_hat <> b.theta_a_hat)"),
            0);
  EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM main.command a JOIN ref.command b" + key +
                      "a.u <> b.u OR a.u_fb <> b.u_fb OR a.u_ilc <> b.u_ilc)"),
            0);
  EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM main.applied_input a JOIN ref.applied_input b" + key +
                      "a.u <> b.u)"),
            0);
  EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM main.ilc_input a JOIN ref.ilc_input b "
                      "USING (plant_id, iteration, idx) WHERE a.u <> b.u"),
            0);
  // U(1) .. U(K) were used by trials; U(K+1), published as the experiment ends, is compared
  // above when the recorder got it before it stopped.
  for (int k = 1; k <= kIterations; ++k) {
    EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM ilc_input WHERE plant_id = 0 AND iteration = " +
                        std::to_string(k)),
              375)
        << "U(" << k << ")";
  }
  // (Trial -1 is the identification trial: as many of its rows as the undisturbed run has.)
  for (const char* table : {"sensor", "command", "estimate", "plant_trial", "estimate_trial"}) {
    const std::string from = std::string("SELECT COUNT(*) FROM ") + table;
    EXPECT_EQ(db.scalar(from + " WHERE plant_id <> 0 OR trial < -1 OR trial > " +
                        std::to_string(kIterations)),
              0)
        << table;
    EXPECT_EQ(db.scalar(from + " WHERE trial = -1"), ref.scalar(from + " WHERE trial = -1"))
        << table;
  }
  EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM plant_trial WHERE plant_id = 0"), kIterations + 1);

  // Every service counted rejections in its status, and the last one names field and value.
  for (const char* role :
       {"plant", "estimator", "controller", "learner", "recorder", "supervisor"}) {
    SCOPED_TRACE(role);
    const std::string w = std::string(" FROM status WHERE plant_id = 0 AND role = '") + role + "'";
    EXPECT_GT(db.scalar("SELECT MAX(messages_rejected)" + w), 0);
    const std::string last =
        db.text("SELECT last_error" + w + " AND last_error <> '' ORDER BY stamp_ns DESC LIMIT 1");
    EXPECT_TRUE(std::regex_search(last, std::regex(R"(^\S+: \S+ = \S+: \S)"))) << last;
  }
  // ... and logged them, rate-limited, naming field and value (the supervisor logs to the
  // run's output).
  for (const char* service : {"plant", "estimator", "controller", "learner", "recorder"}) {
    const std::string log = readFile(bad.out / "logs" / (std::string(service) + ".log"));
    EXPECT_TRUE(std::regex_search(log, kRejectionLine)) << service << ":\n" << log;
  }
  EXPECT_TRUE(std::regex_search(bad.output, kRejectionLine)) << bad.output;
}

}  // namespace
