// flexarm-monitor on a running experiment: it discovers every service, sees the loop running
// and the topics' rates; and a partitioned lab of two rigs, seen through --partition plant-*.
// The services run on their own domain (loopback profile), the plants on the realtime clock so
// that a trial lasts its 6 s while the monitor looks; they are stopped when it has printed.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <thread>

#include "run/process_group.hpp"

namespace fs = std::filesystem;

namespace {

constexpr int kDomain = 165;

std::string capture(const std::string& cmd) {
  std::string out;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return out;
  char buf[4096];
  std::size_t n = 0;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) out.append(buf, n);
  pclose(pipe);
  return out;
}

const std::string kProfile = FLEXARM_SOURCE_DIR "/deploy/profiles/flexarm.xml";

// The services of one experiment on `domain` (loopback profile), each logging to WORK/NAME.log
// in a fresh WORK under the test's temporary folder; the monitor's one JSON view of them.
class Services {
 public:
  Services(const std::string& folder, int domain)
      : work_(fs::path(::testing::TempDir()) / folder), domain_(domain) {
    fs::remove_all(work_);
    fs::create_directories(work_);
  }
  const fs::path& work() const { return work_; }

  // flexarm-SERVICE as process NAME with the common options and `extra`.
  void start(const std::string& service, const std::string& name,
             const std::vector<std::string>& extra) {
    flexarm::run::ProcessSpec s;
    s.name = name;
    s.argv = {FLEXARM_BIN_DIR "/flexarm-" + service,
              "--config",
              FLEXARM_SOURCE_DIR "/deploy/config/paper.yaml",
              "--domain",
              std::to_string(domain_),
              "--profile",
              kProfile,
              "--participant-profile",
              "flexarm_participant_loopback"};
    s.argv.insert(s.argv.end(), extra.begin(), extra.end());
    s.log_file = (work_ / (name + ".log")).string();
    group_.start(s, {});
  }

  // flexarm-monitor --once --json --seconds 5 `options`; its stderr to WORK/ERR.
  nlohmann::json monitor(const std::string& options, const std::string& err) {
    const std::string out = capture(
        "timeout -k 5 40 " FLEXARM_BIN_DIR "/flexarm-monitor --once --json --seconds 5 --domain " +
        std::to_string(domain_) + " --profile " + kProfile +
        " --participant-profile flexarm_participant_loopback" + options + " 2>" +
        (work_ / err).string());
    return nlohmann::json::parse(out, nullptr, false);
  }

  void stop() { group_.stopAll(std::chrono::milliseconds(3000)); }

 private:
  fs::path work_;
  int domain_;
  flexarm::run::ProcessGroup group_;
};

// Starts the six services of a one-iteration experiment (the plant on the realtime clock),
// with `extra` for each (e.g. --security-dir DIR).
void startLab(Services& run, const std::vector<std::string>& extra = {}) {
  auto with = [&](std::vector<std::string> v) {
    v.insert(v.end(), extra.begin(), extra.end());
    return v;
  };
  run.start("recorder", "recorder", with({"--db", (run.work() / "run.db").string()}));
  for (const char* name : {"learner", "estimator", "controller"}) run.start(name, name, with({}));
  run.start("plant", "plant", with({"--clock", "realtime"}));
  run.start("supervisor", "supervisor", with({"--iterations", "1"}));
}

// What the monitor sees of the running lab of startLab: every service's participant on one
// host, their status, the topics with their writers and readers, the loop running.
void expectSeesTheWholeLab(const nlohmann::json& j) {
  ASSERT_TRUE(j.is_object()) << "monitor printed: " << j.dump();
  const std::string out = j.dump();

  // Every service's participant, and the host they share.
  std::set<std::string> names;
  for (const auto& p : j["participants"]) names.insert(p["name"].get<std::string>());
  for (const char* role :
       {"plant", "controller", "estimator", "learner", "recorder", "supervisor"}) {
    EXPECT_EQ(names.count(std::string("flexarm-") + role + "-0"), 1u) << role << " in " << out;
  }
  ASSERT_GE(j["hosts"].size(), 1u);
  for (const auto& p : j["participants"]) {
    EXPECT_FALSE(p["host"].get<std::string>().empty()) << p.dump();
  }

  // Their status, and the topics with writers and readers.
  std::set<std::string> roles;
  for (const auto& s : j["services"]) roles.insert(s["role"].get<std::string>());
  EXPECT_EQ(roles.size(), 6u) << j["services"].dump();
  bool sensor = false;
  for (const auto& t : j["topics"]) {
    if (t["name"] == "flexarm/sensor") {
      sensor = true;
      EXPECT_EQ(t["type"], "ilc::SensorSample");
      EXPECT_GE(t["writers"].get<int>(), 1);
      EXPECT_GE(t["readers"].get<int>(), 3);  // controller, estimator, recorder
      // Realtime clock, T = 16 ms: 62.5 Hz while the trial runs on an idle machine; the window
      // may reach back before its start and a loaded machine is late, so only: it flows.
      EXPECT_GT(t["samples"].get<int>(), 0);
      EXPECT_GT(t["rate_hz"].get<double>(), 0.0);
    }
  }
  EXPECT_TRUE(sensor) << j["topics"].dump();

  // Trial 0 is running and the controller answers the samples.
  ASSERT_FALSE(j["plant"].is_null()) << out;
  EXPECT_EQ(j["plant"]["trial"], 0);
  EXPECT_GT(j["loop"]["answered"].get<int>(), 0);
  EXPECT_FALSE(j["loop"]["latency_p50_us"].is_null());
}

TEST(MonitorE2E, DiscoversEveryServiceOfARunningExperiment) {
  Services run("flexarm_monitor_e2e", kDomain);
  startLab(run);
  const nlohmann::json j = run.monitor("", "monitor.err");
  run.stop();
  expectSeesTheWholeLab(j);
}

// A secured lab (every service with its identity of tools/lab secure-init's directory, domain
// 178): the monitor without security sees none of it; with --security-dir, as the
// subscribe-only monitor identity, it sees what it sees of an open lab.
TEST(MonitorE2E, ASecuredLabIsSeenWithTheMonitorIdentityAsAnOpenOne) {
  Services run("flexarm_monitor_secure_e2e", 178);
  const fs::path dir = run.work() / "security";
  const std::string init = FLEXARM_SOURCE_DIR "/tools/security/secure_init.sh --dir '" +
                           dir.string() + "' > '" + (run.work() / "secure_init.log").string() +
                           "' 2>&1";
  ASSERT_EQ(std::system(init.c_str()), 0) << init;
  startLab(run, {"--security-dir", dir.string()});
  // The secured view first, while trial 0 runs (6 s on the realtime clock).
  const nlohmann::json secured =
      run.monitor(" --security-dir '" + dir.string() + "'", "monitor_secure.err");
  const nlohmann::json open = run.monitor("", "monitor_open.err");
  run.stop();

  // Without an identity: participant announcements at most (SPDP is never protected), but no
  // endpoint, no status, no sample.
  ASSERT_TRUE(open.is_object()) << "monitor printed: " << open.dump();
  EXPECT_TRUE(open["services"].empty()) << open.dump();
  EXPECT_TRUE(open["plant"].is_null()) << open.dump();
  for (const auto& t : open["topics"]) {
    if (t["name"].get<std::string>().rfind("flexarm/", 0) != 0) continue;
    EXPECT_EQ(t["writers"].get<int>(), 0) << t.dump();
    EXPECT_EQ(t["samples"].get<int>(), 0) << t.dump();
  }
  std::cout << "[ monitor  ] open monitor on the secured lab: " << open["participants"].size()
            << " participants announced, " << open["topics"].size() << " topics; secured: "
            << secured["participants"].size() << " participants, " << secured["topics"].size()
            << " topics\n";
  expectSeesTheWholeLab(secured);
}

TEST(MonitorE2E, RefusesABadConfig) {
  const std::string out = capture(FLEXARM_BIN_DIR
                                  "/flexarm-monitor --once --seconds 0 --config /nonexistent.yaml "
                                  "2>&1; echo status=$?");
  EXPECT_NE(out.find("status=2"), std::string::npos) << out;
}

}  // namespace

// A lab of two rigs as flexarm-run --plants 2 starts it (a plant each in its partition
// plant-P; one estimator, controller and supervisor for both with --rig-partitions; learner
// and recorder in plant-*): flexarm-monitor --partition 'plant-*' sees both rigs' services
// and their samples, and without it (the default partition) sees none of their statuses.
TEST(MonitorE2E, APartitionedLabIsSeenThroughPlantStar) {
  Services run("flexarm_monitor_e2e_lab", 166);
  const std::vector<std::string> lab = {"--plant-ids", "0-1", "--partition", "plant-*"};
  const std::vector<std::string> shared = {"--plant-ids", "0-1", "--rig-partitions"};
  std::vector<std::string> recorder = lab;
  recorder.insert(recorder.end(), {"--udp-only", "--db", (run.work() / "run.db").string()});
  run.start("recorder", "recorder", recorder);
  run.start("learner", "learner", lab);
  run.start("estimator", "estimator", shared);
  run.start("controller", "controller", shared);
  for (const char* p : {"0", "1"})
    run.start("plant", std::string("plant-") + p,
              {"--plant-id", p, "--partition", std::string("plant-") + p, "--clock", "realtime"});
  std::vector<std::string> supervisor = shared;
  supervisor.insert(supervisor.end(), {"--iterations", "3"});
  run.start("supervisor", "supervisor", supervisor);

  const nlohmann::json seen = run.monitor(" --partition 'plant-*'", "monitor_lab.err");
  const nlohmann::json outside = run.monitor("", "monitor_default.err");
  run.stop();

  ASSERT_TRUE(seen.is_object()) << "monitor printed: " << seen.dump();
  std::set<std::pair<std::string, int>> services;
  for (const auto& s : seen["services"])
    services.insert({s["role"].get<std::string>(), s["plant_id"].get<int>()});
  for (const char* role : {"plant", "controller", "estimator", "supervisor"})
    for (int p : {0, 1})
      EXPECT_EQ(services.count({role, p}), 1u) << role << " of plant " << p << " in "
                                                << seen["services"].dump();
  bool sensor = false;
  for (const auto& t : seen["topics"]) {
    if (t["name"] != "flexarm/sensor") continue;
    sensor = true;
    EXPECT_EQ(t["writers"].get<int>(), 2) << "each rig's plant";
    EXPECT_GT(t["samples"].get<int>(), 0);
  }
  EXPECT_TRUE(sensor) << seen["topics"].dump();

  ASSERT_TRUE(outside.is_object()) << "monitor printed: " << outside.dump();
  EXPECT_TRUE(outside["services"].empty())
      << "the default partition matches no rig's status writer: " << outside["services"].dump();
}
