// flexarm-learner as a process on the test's own DDS domain (loopback profile): one learner
// serves many plants at once, each with its own iteration, input and status, computes the
// updates in its loop and exits when every plant's experiment is done.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>
#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "config/experiment_config.hpp"
#include "dds/participant.hpp"
#include "dds/reader.hpp"
#include "dds/topics.hpp"
#include "dds/writer.hpp"
#include "learner/learner_core.hpp"
#include "protocol/trial_control.hpp"
#include "reference/s_curve.hpp"
#include "test_environment.hpp"

extern char** environ;

namespace flexarm::learner {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

const std::string kConfig = FLEXARM_SOURCE_DIR "/deploy/config/paper.yaml";

bool eventually(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (!done()) {
    if (Clock::now() >= deadline) return done();
    std::this_thread::sleep_for(10ms);
  }
  return true;
}

// flexarm-learner with `extra` options on `domain`, its log in `log`.
class LearnerProcess {
 public:
  LearnerProcess(int domain, const std::vector<std::string>& extra, const std::string& log)
      : log_(log) {
    std::vector<std::string> args = {FLEXARM_BIN_DIR "/flexarm-learner",
                                     "--config",
                                     kConfig,
                                     "--domain",
                                     std::to_string(domain),
                                     "--profile",
                                     dds::testing::test_profiles(),
                                     "--participant-profile",
                                     std::string(dds::profile::kParticipantLoopback)};
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    if (posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
  }
  ~LearnerProcess() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  bool started() const { return pid_ > 0; }
  // The exit status within `timeout`, or -1.
  int wait(std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        exited_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(20ms);
    }
    return -1;
  }
  std::string log() const {
    std::ifstream in(log_);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

 private:
  std::string log_;
  pid_t pid_ = -1;
  bool exited_ = false;
};

// The test's side of the protocol: plant and estimator records in, inputs out, per plant.
struct Lab {
  explicit Lab(int domain)
      : participant([domain] {
          dds::DdsOptions o = dds::testing::loopback_options("learner_node_test");
          o.domain_id = domain;
          return o;
        }()),
        plant_writer(participant, dds::topic::kPlantTrial, dds::profile::kTrialWriter),
        estimate_writer(participant, dds::topic::kEstimateTrial, dds::profile::kTrialWriter),
        control_writer(participant, dds::topic::kTrialControl, dds::profile::kControlWriter),
        status_writer(participant, dds::topic::kStatus, dds::profile::kStatusWriter),
        input_reader(participant, dds::topic::kIlcInput, dds::profile::kTrialReader,
                     dds::ReaderMode::Queue),
        status_reader(participant, dds::topic::kStatus, dds::profile::kStatusReader,
                      dds::ReaderMode::Queue) {}

  // Takes every input received so far into `inputs[plant][iteration]`, learner statuses into
  // `ready[plant]` and `learner_status[plant]` (the newest).
  void poll() {
    for (ilc::IlcInput& in : input_reader.drain()) inputs[in.plant_id()][in.iteration()] = in;
    for (const ilc::ServiceStatus& s : status_reader.drain()) {
      if (s.role() != ilc::ROLE_LEARNER) continue;
      ready[s.plant_id()] = s.ready_trial();
      learner_status[s.plant_id()] = s;
    }
  }
  bool hasInput(std::uint32_t plant, std::int32_t iteration) const {
    const auto it = inputs.find(plant);
    return it != inputs.end() && it->second.count(iteration) != 0;
  }

  dds::DdsParticipant participant;
  dds::Writer<ilc::PlantTrial> plant_writer;
  dds::Writer<ilc::EstimateTrial> estimate_writer;
  dds::Writer<ilc::TrialControl> control_writer;
  dds::Writer<ilc::ServiceStatus> status_writer;
  dds::Reader<ilc::IlcInput> input_reader;
  dds::Reader<ilc::ServiceStatus> status_reader;
  std::map<std::uint32_t, std::map<std::int32_t, ilc::IlcInput>> inputs;
  std::map<std::uint32_t, std::int32_t> ready;
  std::map<std::uint32_t, ilc::ServiceStatus> learner_status;
};

// Trial 0 of plant p as measured: the arm at (0.9 + p / 100) times the reference, so every
// plant has its own error and its own U(1).
std::pair<ilc::PlantTrial, ilc::EstimateTrial> trialZero(std::uint32_t p) {
  const ExperimentConfig cfg = loadExperimentConfig(kConfig);
  const SCurve ref = sampleSCurve(cfg.reference, cfg.sample_time);
  std::vector<double> theta(ref.angle.data(), ref.angle.data() + ref.angle.size());
  for (double& v : theta) v *= 0.9 + p / 100.0;
  ilc::PlantTrial t;
  t.plant_id(p);
  t.trial(0);
  t.attempt(1);
  t.outcome(ilc::TRIAL_COMPLETED);
  t.start_ns(1);
  t.end_ns(2);
  t.theta_m(std::vector<double>(theta.size(), 0.0));
  t.arm_acc(std::vector<double>(theta.size(), 0.0));
  t.theta_a_encoder(theta);
  t.u(std::vector<double>(theta.size() - 1, 0.0));
  ilc::EstimateTrial e;
  e.plant_id(p);
  e.trial(0);
  e.attempt(1);
  e.estimator("accelerometer");
  e.theta_a_hat(theta);
  return {t, e};
}

ilc::TrialControl done(std::uint32_t p) {
  return protocol::trialControl(p, protocol::AttemptId{1, 1}, ilc::EXPERIMENT_DONE, 375);
}

// 32 plants in one learner process (--plant-ids 0-31): U(0) = 0 for every plant, then each
// plant's trial-0 records give its own U(1), equal to LearnerCore's in this process (same
// arithmetic: 1e-12 absolute); each plant's learner status reaches ready_trial 1; the update
// latency is logged per update; records of trial 0 delivered again are stale (counted, not
// rejected) while a record of attempt 0 is rejected; EXPERIMENT_DONE for all 32 ends it with
// status 0.
TEST(LearnerNode, ServesThirtyTwoPlantsInOneProcess) {
  constexpr std::uint32_t kPlants = 32;
  const int domain = dds::testing::test_domain();
  Lab lab(domain);
  LearnerProcess learner(domain, {"--plant-ids", "0-31"},
                         ::testing::TempDir() + "/learner_node_32.log");
  ASSERT_TRUE(learner.started());
  ASSERT_TRUE(eventually(
      [&] {
        lab.poll();
        for (std::uint32_t p = 0; p < kPlants; ++p)
          if (!lab.hasInput(p, 0)) return false;
        return true;
      },
      30s))
      << learner.log();
  for (std::uint32_t p = 0; p < kPlants; ++p) {
    for (double u : lab.inputs[p][0].u()) ASSERT_EQ(u, 0.0);
  }
  LearnerCore reference(loadExperimentConfig(kConfig));
  std::map<std::uint32_t, ilc::IlcInput> want;
  for (std::uint32_t p = 0; p < kPlants; ++p) {
    auto [t, e] = trialZero(p);
    reference.initialInput(p);
    reference.onPlantTrial(t);
    const Outcome out = reference.onEstimateTrial(e);
    ASSERT_EQ(out.disposition, Disposition::kUpdated) << out.reason();
    want[p] = *out.input;
    ASSERT_TRUE(lab.plant_writer.write(t));
    ASSERT_TRUE(lab.estimate_writer.write(e));
  }
  ASSERT_TRUE(eventually(
      [&] {
        lab.poll();
        for (std::uint32_t p = 0; p < kPlants; ++p)
          if (!lab.hasInput(p, 1) || lab.ready[p] < 1) return false;
        return true;
      },
      30s))
      << learner.log();
  for (std::uint32_t p = 0; p < kPlants; ++p) {
    SCOPED_TRACE("plant " + std::to_string(p));
    const std::vector<double>& got = lab.inputs[p][1].u();
    ASSERT_EQ(got.size(), want[p].u().size());
    for (std::size_t i = 0; i < got.size(); ++i) EXPECT_NEAR(got[i], want[p].u()[i], 1e-12);
  }
  EXPECT_NE(lab.inputs[0][1].u(), lab.inputs[31][1].u());
  // Now at iteration 1: plant 0 gets trial 0's PlantTrial again and plant 1 an EstimateTrial
  // of trial 0 attempt 2 (history: stale, no rejection), plant 2 an EstimateTrial of trial 1
  // with attempt 0 (malformed: rejected). One record per plant: the topics keep the last
  // sample per plant. Each of the three has then had 3 records.
  {
    ASSERT_TRUE(lab.plant_writer.write(trialZero(0).first));
    ilc::EstimateTrial late = trialZero(1).second;
    late.attempt(2);
    ASSERT_TRUE(lab.estimate_writer.write(late));
    ilc::EstimateTrial bad = trialZero(2).second;
    bad.trial(1);
    bad.attempt(0);
    ASSERT_TRUE(lab.estimate_writer.write(bad));
  }
  ASSERT_TRUE(eventually(
      [&] {
        lab.poll();
        for (std::uint32_t p = 0; p < 3; ++p) {
          const auto it = lab.learner_status.find(p);
          if (it == lab.learner_status.end() || it->second.messages_in() < 3) return false;
        }
        return true;
      },
      30s))
      << learner.log();
  for (std::uint32_t p = 0; p < 3; ++p) {
    SCOPED_TRACE("plant " + std::to_string(p));
    const ilc::ServiceStatus& st = lab.learner_status[p];
    EXPECT_EQ(st.messages_in(), 3u);
    EXPECT_EQ(st.messages_rejected(), p == 2 ? 1u : 0u) << st.last_error().to_string();
    EXPECT_EQ(st.ready_trial(), 1);
  }
  EXPECT_EQ(lab.learner_status[2].last_error().to_string(),
            "estimate_trial: attempt = 0: attempts start at 1");
  lab.poll();
  for (std::uint32_t p = 0; p < 3; ++p)
    EXPECT_FALSE(lab.hasInput(p, 2)) << "plant " << p << " learnt from a stale record";
  for (std::uint32_t p = 0; p < kPlants; ++p) ASSERT_TRUE(lab.control_writer.write(done(p)));
  EXPECT_EQ(learner.wait(20s), 0) << learner.log();
  const std::string log = learner.log();
  EXPECT_NE(log.find("32 updates, 0 refused, 1 malformed, 0 ignored, 2 stale"), std::string::npos)
      << log;
  std::size_t lines = 0;
  for (std::size_t at = log.find("after receipt of the second record"); at != std::string::npos;
       at = log.find("after receipt of the second record", at + 1))
    ++lines;
  EXPECT_EQ(lines, kPlants) << log;
}

// --all-plants: a plant becomes served when its status appears (here plants 5 and 9), so its
// supervisor finds a learner status and U(0) before the first trial.
TEST(LearnerNode, AllPlantsServesEveryPlantThatAppears) {
  const int domain = dds::testing::test_domain() + 2;
  Lab lab(domain);
  LearnerProcess learner(domain, {"--all-plants"}, ::testing::TempDir() + "/learner_node_all.log");
  ASSERT_TRUE(learner.started());
  for (std::uint32_t p : {5u, 9u}) {
    ilc::ServiceStatus s;
    s.role(ilc::ROLE_PLANT);
    s.plant_id(p);
    s.ready_trial(-1);
    ASSERT_TRUE(lab.status_writer.write(s));
  }
  ASSERT_TRUE(eventually(
      [&] {
        lab.poll();
        return lab.hasInput(5, 0) && lab.hasInput(9, 0) && lab.ready.count(5) && lab.ready.count(9);
      },
      30s))
      << learner.log();
  EXPECT_FALSE(lab.hasInput(0, 0));
  EXPECT_EQ(lab.ready[5], 0);
  ASSERT_TRUE(lab.control_writer.write(done(5)));
  EXPECT_EQ(learner.wait(1s), -1) << "plant 9 is not done yet";
  ASSERT_TRUE(lab.control_writer.write(done(9)));
  EXPECT_EQ(learner.wait(20s), 0) << learner.log();
}

}  // namespace
}  // namespace flexarm::learner
