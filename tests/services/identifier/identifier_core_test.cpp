#include "identifier/identifier_core.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "identification/prbs_signal.hpp"

namespace flexarm::identifier {
namespace {

constexpr std::uint32_t kPlant = 2;
constexpr int kNid = 200;  // 3.2 s / 0.016 s

ExperimentConfig config(const std::string& mode = "open_loop") {
  ExperimentConfig cfg = loadExperimentConfig(FLEXARM_SOURCE_DIR "/deploy/config/paper.yaml");
  cfg.identification.duration = 3.2;
  cfg.identification.mode = mode;
  cfg.identification.kp = 2.0;
  cfg.identification.amplitude = 1.5;
  return cfg;
}

IdentifierSettings settings() {
  IdentifierSettings s;
  s.plant_id = kPlant;
  s.max_repeats = 1;
  s.ready_timeout = 5.0;
  s.trial_timeout = 5.0;
  return s;
}

ilc::ServiceStatus status(ilc::ServiceRole role) {
  ilc::ServiceStatus s;
  s.plant_id(kPlant);
  s.role(role);
  s.ready_trial(-1);
  return s;
}

ilc::TrialState state(ilc::TrialPhase phase, std::int32_t trial = kIdentificationTrial,
                      std::uint32_t attempt = 1) {
  ilc::TrialState s;
  s.plant_id(kPlant);
  s.trial(trial);
  s.attempt(attempt);
  s.phase(phase);
  return s;
}

ilc::SensorSample sample(std::uint32_t t, double theta_m,
                         std::int32_t trial = kIdentificationTrial, std::uint32_t attempt = 1) {
  ilc::SensorSample s;
  s.plant_id(kPlant);
  s.trial(trial);
  s.attempt(attempt);
  s.index(t);
  s.stamp_ns(100 + t);
  s.theta_m(theta_m);
  return s;
}

// theta_m(t) of the fake plant and the record it reports for the commands it got.
double thetaAt(std::uint32_t t) { return 0.01 * t - 0.5; }

ilc::PlantTrial record(const std::vector<double>& u, bool completed = true,
                       std::uint32_t attempt = 1) {
  ilc::PlantTrial p;
  p.plant_id(kPlant);
  p.trial(kIdentificationTrial);
  p.attempt(attempt);
  p.outcome(completed ? ilc::TRIAL_COMPLETED : ilc::TRIAL_ABORTED);
  std::vector<double> theta(u.size() + 1);
  for (std::size_t t = 0; t < theta.size(); ++t) theta[t] = thetaAt(static_cast<std::uint32_t>(t));
  p.theta_m(theta);
  p.arm_acc(std::vector<double>(theta.size(), 0.0));
  p.theta_a_encoder(std::vector<double>(theta.size(), 0.0));
  p.u(u);
  if (!completed) p.reason("no command for t = 3 within 2 s");
  return p;
}

// Brings the core to RUNNING: services up, RESET, READY, START.
void start(IdentifierCore& core, double& now) {
  core.onStatus(status(ilc::ROLE_PLANT));
  core.onStatus(status(ilc::ROLE_RECORDER));
  IdentifierCore::Action a = core.step(now);
  ASSERT_TRUE(a.control);
  EXPECT_EQ(a.control->command(), ilc::TRIAL_RESET);
  EXPECT_EQ(a.control->trial(), kIdentificationTrial);
  EXPECT_EQ(a.control->samples(), static_cast<std::uint32_t>(kNid));
  EXPECT_EQ(a.control->plant_id(), kPlant);
  core.onTrialState(state(ilc::PHASE_READY));
  a = core.step(now += 0.1);
  ASSERT_TRUE(a.control);
  EXPECT_EQ(a.control->command(), ilc::TRIAL_START);
}

// Answers every sample; returns the commanded u.
std::vector<double> runSamples(IdentifierCore& core) {
  std::vector<double> u;
  for (std::uint32_t t = 0; t <= static_cast<std::uint32_t>(kNid); ++t) {
    const auto cmd = core.onSensor(sample(t, thetaAt(t)), 1000 + t);
    if (t == static_cast<std::uint32_t>(kNid)) {
      EXPECT_FALSE(cmd);
      break;
    }
    EXPECT_TRUE(cmd) << "t = " << t;
    if (!cmd) break;
    EXPECT_EQ(cmd->index(), t);
    EXPECT_EQ(cmd->trial(), kIdentificationTrial);
    u.push_back(cmd->u());
  }
  return u;
}

// Open loop: u(t) is the configured PRBS itself, carried in u_ilc too; the completed record
// becomes the identification data (applied u, theta_m(0 .. N-1)).
TEST(IdentifierCore, OpenLoopSendsThePrbsAndTakesTheRecord) {
  const ExperimentConfig cfg = config();
  IdentifierCore core(cfg, settings());
  double now = 0.0;
  start(core, now);
  const Eigen::VectorXd prbs = PrbsSignal::sequence(
      PrbsSpec{cfg.identification.amplitude, cfg.identification.change_probability,
               cfg.identification.seed},
      kNid);
  EXPECT_EQ(core.excitation(), prbs);
  const std::vector<double> u = runSamples(core);
  ASSERT_EQ(u.size(), static_cast<std::size_t>(kNid));
  for (int t = 0; t < kNid; ++t) EXPECT_EQ(u[t], prbs(t)) << "t = " << t;
  const ilc::ActuatorCommand c = core.command(7, 3.0, 0);
  EXPECT_EQ(c.u_ilc(), prbs(7));
  EXPECT_EQ(c.u_fb(), 0.0);
  EXPECT_FALSE(core.onPlantTrial(record(u)));
  EXPECT_FALSE(core.done());
  const IdentifierCore::Action a = core.step(now += 0.1);
  ASSERT_TRUE(core.done());
  EXPECT_FALSE(a.control);
  const IdentificationData& d = core.record();
  EXPECT_EQ(d.T, cfg.sample_time);
  ASSERT_EQ(d.size(), kNid);
  EXPECT_EQ(d.u(5), u[5]);
  EXPECT_EQ(d.y(5), thetaAt(5));
  EXPECT_EQ(core.attempts(), 1);
}

// Closed loop: u = u_prbs - kp theta_m, u_fb = -kp theta_m, clamped to controller.u_max.
TEST(IdentifierCore, ClosedLoopFeedsBackTheMotorAngle) {
  const ExperimentConfig cfg = config("closed_loop");
  IdentifierCore core(cfg, settings());
  const double prbs = core.excitation()(3);
  const ilc::ActuatorCommand c = core.command(3, 0.25, 77);
  EXPECT_EQ(c.u_ilc(), prbs);
  EXPECT_EQ(c.u_fb(), -2.0 * 0.25);
  EXPECT_EQ(c.u(), prbs - 0.5);
  EXPECT_EQ(c.sensor_stamp_ns(), 77u);
  EXPECT_EQ(core.command(3, -100.0, 0).u(), cfg.controller.u_max);
  EXPECT_EQ(core.command(3, 100.0, 0).u(), -cfg.controller.u_max);
}

// The plant's transient-local history may still hold an earlier identification's record: a
// completed record before this attempt has answered sample N - 1 is not taken.
TEST(IdentifierCore, AnEarlierRecordIsNotTaken) {
  IdentifierCore core(config(), settings());
  double now = 0.0;
  EXPECT_FALSE(core.onPlantTrial(record(std::vector<double>(kNid, 9.0))));  // before START
  start(core, now);
  EXPECT_FALSE(core.onPlantTrial(record(std::vector<double>(kNid, 9.0))));  // before N - 1
  EXPECT_FALSE(core.step(now += 0.1).control);
  EXPECT_FALSE(core.done());
  const std::vector<double> u = runSamples(core);
  core.onPlantTrial(record(u));
  core.step(now += 0.1);
  ASSERT_TRUE(core.done());
  EXPECT_EQ(core.record().u(0), u[0]);
}

TEST(IdentifierCore, AnAbortedTrialIsRepeatedThenGivenUp) {
  IdentifierCore core(config(), settings());  // max_repeats 1
  double now = 0.0;
  start(core, now);
  (void)core.onSensor(sample(0, 0.0), 1);
  core.onPlantTrial(record({0.1}, false));
  IdentifierCore::Action a = core.step(now += 0.1);
  ASSERT_TRUE(a.control);
  EXPECT_EQ(a.control->command(), ilc::TRIAL_RESET);
  EXPECT_EQ(a.control->attempt(), 2u);  // the repeat is attempt 2 on the wire
  ASSERT_FALSE(a.log.empty());
  EXPECT_NE(a.log[0].find("no command for t = 3"), std::string::npos) << a.log[0];
  // Attempt 1's READY (late) does not start the repeat; attempt 2's does.
  core.onTrialState(state(ilc::PHASE_READY, kIdentificationTrial, 1));
  EXPECT_FALSE(core.step(now += 0.1).control);
  core.onTrialState(state(ilc::PHASE_READY, kIdentificationTrial, 2));
  a = core.step(now += 0.1);
  ASSERT_TRUE(a.control);
  EXPECT_EQ(a.control->command(), ilc::TRIAL_START);
  EXPECT_EQ(a.control->attempt(), 2u);
  // Attempt 1's samples are not answered any more; the repeat answers from index 0 again.
  EXPECT_FALSE(core.onSensor(sample(1, 0.0, kIdentificationTrial, 1), 2));
  const auto c = core.onSensor(sample(0, 0.0, kIdentificationTrial, 2), 2);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->attempt(), 2u);
  core.onPlantTrial(record({0.1}, false, 1));  // attempt 1's record again: not this outcome
  EXPECT_FALSE(core.step(now += 0.1).control);
  EXPECT_FALSE(core.failed());
  core.onPlantTrial(record({0.1}, false, 2));
  core.step(now += 0.1);
  EXPECT_TRUE(core.failed());
  EXPECT_NE(core.failure().find("after 1 repeats"), std::string::npos) << core.failure();
}

TEST(IdentifierCore, IgnoresOtherPlantsAndTrialsAndRejectsMalformedSamples) {
  IdentifierCore core(config(), settings());
  double now = 0.0;
  EXPECT_FALSE(core.onSensor(sample(0, 0.0), 0));  // not running yet
  EXPECT_FALSE(core.lastWasRejected());
  start(core, now);
  EXPECT_FALSE(core.onSensor(sample(0, 0.0, 0), 0));  // a learning trial: not ours
  EXPECT_FALSE(core.lastWasRejected());
  ilc::SensorSample other = sample(0, 0.0);
  other.plant_id(kPlant + 1);
  EXPECT_FALSE(core.onSensor(other, 0));
  EXPECT_FALSE(core.lastWasRejected());
  EXPECT_FALSE(core.onSensor(sample(0, std::nan("")), 0));
  ASSERT_TRUE(core.lastWasRejected());
  EXPECT_EQ(core.lastRejection().field, "theta_m");
  const std::optional<ilc::ActuatorCommand> first = core.onSensor(sample(0, 0.0), 0);
  ASSERT_TRUE(first);
  // The same sample again (a lockstep plant re-sends it when no command came): the same
  // command again, not an error.
  const std::optional<ilc::ActuatorCommand> again = core.onSensor(sample(0, 0.0), 1);
  ASSERT_TRUE(again);
  EXPECT_FALSE(core.lastWasRejected());
  EXPECT_EQ(again->u(), first->u());
  EXPECT_EQ(again->sensor_stamp_ns(), first->sensor_stamp_ns());
  // Index 0 again with other values is a duplicate.
  EXPECT_FALSE(core.onSensor(sample(0, 0.5), 0));
  ASSERT_TRUE(core.lastWasRejected());
  EXPECT_EQ(core.lastRejection().field, "index");
  EXPECT_FALSE(core.onSensor(sample(kNid + 1, 0.0), 0));
  ASSERT_TRUE(core.lastWasRejected());
  EXPECT_EQ(core.lastRejection().value, std::to_string(kNid + 1));
  // A state of another trial does not count as READY.
  IdentifierCore fresh(config(), settings());
  fresh.onStatus(status(ilc::ROLE_PLANT));
  fresh.onStatus(status(ilc::ROLE_RECORDER));
  ASSERT_TRUE(fresh.step(0.0).control);
  fresh.onTrialState(state(ilc::PHASE_READY, 0));
  EXPECT_FALSE(fresh.step(0.1).control);
  // A completed record of the wrong size is rejected and not taken.
  for (std::uint32_t t = 1; t <= static_cast<std::uint32_t>(kNid); ++t)
    (void)core.onSensor(sample(t, thetaAt(t)), t);
  ilc::PlantTrial short_record = record(std::vector<double>(kNid, 0.0));
  short_record.theta_m().resize(10);
  const auto r = core.onPlantTrial(short_record);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->field, "theta_m.size");
  core.step(now += 0.1);
  EXPECT_FALSE(core.done());
}

// The paper's stale timeout is 0.1 s: after a silence longer than that, the command for the
// next index is sent once, from the last theta_m.
TEST(IdentifierCore, SendsTheNextCommandWhenTheSensorStreamStops) {
  IdentifierCore core(config("closed_loop"), settings());
  double now = 0.0;
  start(core, now);
  ASSERT_TRUE(core.onSensor(sample(0, 0.3), 1'000'000'000));
  EXPECT_FALSE(core.staleCommand(1'050'000'000));
  const auto stale = core.staleCommand(1'150'000'000);
  ASSERT_TRUE(stale);
  EXPECT_EQ(stale->index(), 1u);
  EXPECT_EQ(stale->u(), core.command(1, 0.3, 0).u());
  EXPECT_FALSE(core.staleCommand(1'300'000'000)) << "once per gap";
  EXPECT_TRUE(core.onSensor(sample(2, 0.3), 1'310'000'000)) << "after the gap: index 2 is next";
}

TEST(IdentifierCore, WaitsForThePlantAndTheRecorder) {
  IdentifierCore core(config(), settings());
  core.onStatus(status(ilc::ROLE_PLANT));
  EXPECT_FALSE(core.step(0.0).control);
  core.step(6.0);
  EXPECT_TRUE(core.failed());
  EXPECT_NE(core.failure().find("recorder"), std::string::npos) << core.failure();

  IdentifierSettings s = settings();
  s.wait_for_recorder = false;
  IdentifierCore without(config(), s);
  without.onStatus(status(ilc::ROLE_PLANT));
  const auto a = without.step(0.0);
  ASSERT_TRUE(a.control);
  EXPECT_EQ(a.control->command(), ilc::TRIAL_RESET);
}

TEST(IdentifierCore, RefusesAnUnusableDuration) {
  ExperimentConfig cfg = config();
  cfg.identification.duration = 1.0;  // 62.5 samples
  EXPECT_THROW(IdentifierCore(cfg, settings()), std::invalid_argument);
  IdentifierSettings s = settings();
  s.max_repeats = -1;
  EXPECT_THROW(IdentifierCore(config(), s), std::invalid_argument);
}

}  // namespace
}  // namespace flexarm::identifier
