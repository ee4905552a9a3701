// PlantCore and the plant's drivers, without DDS: the node's calls are made by hand.
#include "plant/plant_core.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "config/experiment_config.hpp"
#include "control/lqg.hpp"
#include "flexarm_idl/names.hpp"
#include "model/rig_simulator.hpp"
#include "plant/plant_driver.hpp"
#include "protocol/trial_control.hpp"
#include "reference/s_curve.hpp"

namespace flexarm::plant {
namespace {

constexpr std::uint32_t kPlant = 3;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846264338327950288;

// A driver whose readings are a known function of the sample count, and which records calls.
class FakeDriver final : public PlantDriver {
 public:
  void reset(int trial) override {
    if (fail_reset) throw std::runtime_error("homing switch not found");
    resets.push_back(trial);
    reads = 0;
  }
  PlantReading read() override {
    if (fail_read_at >= 0 && reads == fail_read_at) throw std::runtime_error("encoder timeout");
    const double t = reads++;
    return PlantReading{0.01 * t, -0.5 * t, 0.02 * t};
  }
  double write(double u) override {
    if (fail_write) throw std::runtime_error("amplifier fault");
    writes.push_back(u);
    return std::clamp(u, -limit, limit);
  }
  void stop() noexcept override { ++stops; }
  bool advancesOnWrite() const noexcept override { return true; }
  std::string describe() const override { return "fake"; }

  std::vector<int> resets;
  std::vector<double> writes;
  int reads = 0;
  int stops = 0;
  double limit = 10.0;
  bool fail_reset = false;
  bool fail_write = false;
  int fail_read_at = -1;
};

// A trial control of attempt `attempt` (the supervisor numbers them 1, 2, ... per trial).
ilc::TrialControl control(ilc::TrialCommandKind kind, std::int32_t trial, std::uint32_t samples,
                          std::uint32_t attempt = 1, std::uint32_t plant = kPlant) {
  return protocol::trialControl(plant, protocol::AttemptId{trial, attempt}, kind, samples);
}

ilc::ActuatorCommand command(std::int32_t trial, std::uint32_t index, double u,
                             std::uint32_t attempt = 1, std::uint32_t plant = kPlant) {
  ilc::ActuatorCommand c;
  c.plant_id(plant);
  c.trial(trial);
  c.attempt(attempt);
  c.index(index);
  c.u(u);
  c.u_fb(u);
  c.u_ilc(0.0);
  return c;
}

// The core's onCommand() for a command that answers the last sample (its sensor_stamp_ns is
// that sample's stamp, as the controller sets it).
CommandResult answer(PlantCore& core, ilc::ActuatorCommand c, std::uint64_t now_ns) {
  c.sensor_stamp_ns(core.sampleStamp());
  return core.onCommand(c, now_ns);
}

// Control `c` at `now_ns` changes nothing: ignored, with no rejection and nothing published.
void expectIgnored(PlantCore& core, const ilc::TrialControl& c, std::uint64_t now_ns) {
  const ControlResult r = core.onControl(c, now_ns);
  EXPECT_EQ(r.kind, ControlResult::Kind::kIgnored)
      << ilc::name(c.command()) << " trial " << c.trial() << " attempt " << c.attempt();
  EXPECT_FALSE(r.rejection) << r.rejection->text();
  EXPECT_TRUE(r.out.empty());
}

// Control `c` at `now_ns` is rejected for its trial and attempt (field "trial", `value`), for
// the reason `why`, and publishes nothing.
void expectTrialRejected(PlantCore& core, const ilc::TrialControl& c, std::uint64_t now_ns,
                         const std::string& field, const std::string& value,
                         const std::string& why) {
  const ControlResult r = core.onControl(c, now_ns);
  EXPECT_EQ(r.kind, ControlResult::Kind::kRejected) << ilc::name(c.command());
  ASSERT_TRUE(r.rejection) << ilc::name(c.command());
  EXPECT_EQ(r.rejection->topic, "flexarm/trial_control");
  EXPECT_EQ(r.rejection->field, field);
  EXPECT_EQ(r.rejection->value, value);
  EXPECT_EQ(r.rejection->why, why);
  EXPECT_TRUE(r.out.empty());
}

PlantCoreSettings settings(int samples, ClockMode clock = ClockMode::Lockstep) {
  return PlantCoreSettings{kPlant, samples, clock};
}

// RESET (k, a) then START (k, a); checks the published states.
void startTrial(PlantCore& core, std::int32_t k, std::uint64_t now = 1000, std::uint32_t a = 1) {
  const int n = core.settings().samples;
  const ControlResult reset = core.onControl(control(ilc::TRIAL_RESET, k, n, a), now);
  ASSERT_EQ(reset.kind, ControlResult::Kind::kReset);
  ASSERT_EQ(reset.out.states.size(), 1u);
  EXPECT_EQ(reset.out.states[0].phase(), ilc::PHASE_READY);
  EXPECT_EQ(reset.out.states[0].trial(), k);
  EXPECT_EQ(reset.out.states[0].attempt(), a);
  const ControlResult start = core.onControl(control(ilc::TRIAL_START, k, n, a), now);
  ASSERT_EQ(start.kind, ControlResult::Kind::kStarted);
  ASSERT_EQ(start.out.states.size(), 1u);
  EXPECT_EQ(start.out.states[0].phase(), ilc::PHASE_RUNNING);
  EXPECT_EQ(start.out.states[0].attempt(), a);
  EXPECT_EQ(core.trial(), k);
  EXPECT_EQ(core.attempt(), a);
  ASSERT_TRUE(core.wantsSample());
}

ExperimentConfig paperConfig() {
  return loadExperimentConfig(FLEXARM_SOURCE_DIR "/deploy/config/paper.yaml");
}

// One lockstep trial of the paper's set-up on the simulated rig, closed by the LQG of
// common/control (protocol step 5 with u_ilc = 0): N + 1 samples in order, a completed record
// whose vectors are exactly the published samples and the applied commands, and whose
// measurements are those of a RigSimulator driven by the same inputs (trial 0's noise stream).
TEST(PlantCore, LockstepTrialWithLqgControllerCompletes) {
  const ExperimentConfig cfg = paperConfig();
  const int n = cfg.trialSamples();
  ASSERT_EQ(n, 375);  // 6 s at 16 ms
  SimulatedPlantDriver driver(cfg.simulator, cfg.sample_time);
  PlantCore core(settings(n), driver);
  LqgController lqg(designLqg(cfg.model, cfg.sample_time, cfg.lqg));
  const Eigen::VectorXd ref = sampleSCurve(cfg.reference, cfg.sample_time).angle;

  startTrial(core, 0, 5000);
  std::vector<ilc::SensorSample> samples;
  std::vector<double> commanded;
  std::optional<Publications> end;
  for (int t = 0; t <= n; ++t) {
    ASSERT_TRUE(core.wantsSample()) << "t = " << t;
    SampleResult s = core.nextSample(6000 + t);
    ASSERT_TRUE(s.sample) << "t = " << t;
    EXPECT_EQ(s.sample->plant_id(), kPlant);
    EXPECT_EQ(s.sample->trial(), 0);
    EXPECT_EQ(s.sample->attempt(), 1u);
    EXPECT_EQ(s.sample->index(), static_cast<std::uint32_t>(t));
    EXPECT_EQ(s.sample->stamp_ns(), 6000u + t);
    samples.push_back(*s.sample);
    if (t == n) {
      ASSERT_FALSE(s.out.empty());
      end = s.out;
      break;
    }
    ASSERT_TRUE(s.out.empty());
    ASSERT_TRUE(core.awaitingCommand());
    const LqgController::Step step = lqg.step(s.sample->theta_m(), ref(t), 0.0);
    ASSERT_TRUE(step.ok);
    const double u = std::clamp(step.u_fb, -cfg.controller.u_max, cfg.controller.u_max);
    commanded.push_back(u);
    const CommandResult c = answer(core, command(0, t, u), 7000 + t);
    ASSERT_EQ(c.kind, CommandResult::Kind::kAccepted) << "t = " << t;
    ASSERT_TRUE(c.out.empty());
  }
  ASSERT_TRUE(end);
  EXPECT_FALSE(core.running());
  EXPECT_EQ(core.phase(), ilc::PHASE_COMPLETED);
  ASSERT_TRUE(end->trial);
  const ilc::PlantTrial& rec = *end->trial;
  EXPECT_EQ(rec.plant_id(), kPlant);
  EXPECT_EQ(rec.trial(), 0);
  EXPECT_EQ(rec.attempt(), 1u);
  EXPECT_EQ(rec.outcome(), ilc::TRIAL_COMPLETED);
  EXPECT_EQ(rec.reason().to_string(), "");
  EXPECT_EQ(rec.missed_commands(), 0u);
  EXPECT_EQ(rec.start_ns(), 5000u);
  EXPECT_EQ(rec.end_ns(), 6000u + n);
  ASSERT_EQ(rec.theta_m().size(), static_cast<std::size_t>(n + 1));
  ASSERT_EQ(rec.arm_acc().size(), static_cast<std::size_t>(n + 1));
  ASSERT_EQ(rec.theta_a_encoder().size(), static_cast<std::size_t>(n + 1));
  ASSERT_EQ(rec.u().size(), static_cast<std::size_t>(n));
  ASSERT_EQ(end->states.size(), 1u);
  EXPECT_EQ(end->states[0].phase(), ilc::PHASE_COMPLETED);
  EXPECT_EQ(end->states[0].attempt(), 1u);
  EXPECT_EQ(end->states[0].index(), static_cast<std::uint32_t>(n));

  RigSimulator replay(cfg.simulator, cfg.sample_time);
  replay.reset(0);
  for (int t = 0; t <= n; ++t) {
    EXPECT_EQ(rec.theta_m()[t], samples[t].theta_m()) << "t = " << t;
    EXPECT_EQ(rec.arm_acc()[t], samples[t].arm_acc()) << "t = " << t;
    EXPECT_EQ(rec.theta_a_encoder()[t], samples[t].theta_a_encoder()) << "t = " << t;
    const RigMeasurement m = replay.measure();
    EXPECT_EQ(rec.theta_m()[t], m.theta_m) << "t = " << t;
    EXPECT_EQ(rec.arm_acc()[t], m.arm_acc) << "t = " << t;
    if (t < n) {
      EXPECT_EQ(rec.u()[t], commanded[t]) << "t = " << t;  // |u| <= u_max: applied as sent
      replay.apply(commanded[t]);
    }
  }
  // The loop is closed: 1.5 s after the motion ends the arm rests near the reference's final
  // 1.5 rad. Tolerance 0.02 rad (1.3 % of the motion) for the steady error that Coulomb
  // friction and the encoder resolution leave (this run ends at 1.4987 rad).
  EXPECT_NEAR(rec.theta_a_encoder()[n], 1.5, 0.02);
}

class LockstepCore : public ::testing::Test {
 protected:
  FakeDriver driver;
  PlantCore core{settings(5), driver};
};

TEST_F(LockstepCore, WrongCommandsAreRejectedAndDoNotAdvance) {
  startTrial(core, 2);
  ASSERT_TRUE(core.nextSample(1).sample);
  ASSERT_TRUE(core.awaitingCommand());
  struct Case {
    ilc::ActuatorCommand cmd;
    const char* field;
  };
  const Case cases[] = {
      {command(2, 1, 0.5), "index"},  // ahead of the index it waits for
      {command(1, 0, 0.5), "trial"},  // another trial
      {command(3, 0, 0.5), "trial"},
      {command(2, 0, 0.5, 2), "attempt"},  // another attempt at the trial
      {command(2, 0, 0.5, 0), "attempt"},
      {command(2, 0, kNaN), "u"},
      {command(2, 0, std::numeric_limits<double>::infinity()), "u"},
  };
  for (const Case& c : cases) {
    const CommandResult r = answer(core, c.cmd, 2);
    EXPECT_EQ(r.kind, CommandResult::Kind::kRejected) << c.field;
    ASSERT_TRUE(r.rejection) << c.field;
    EXPECT_EQ(r.rejection->field, c.field);
    EXPECT_EQ(r.rejection->topic, "flexarm/command");
    EXPECT_FALSE(r.rejection->why.empty());
    EXPECT_TRUE(r.out.empty());
    EXPECT_TRUE(core.awaitingCommand());
    EXPECT_EQ(core.index(), 0u);
  }
  // Another plant's command: ignored, not an error.
  EXPECT_EQ(answer(core, command(2, 0, 0.5, 1, kPlant + 1), 2).kind,
            CommandResult::Kind::kOtherPlant);
  EXPECT_TRUE(driver.writes.empty()) << "no rejected command reached the actuator";
  EXPECT_EQ(driver.reads, 1);

  // The right one is taken; a duplicate of it is then refused (no command due before sample 1).
  EXPECT_EQ(answer(core, command(2, 0, 0.5), 3).kind, CommandResult::Kind::kAccepted);
  EXPECT_EQ(driver.writes, std::vector<double>{0.5});
  EXPECT_TRUE(core.wantsSample());
  EXPECT_EQ(core.index(), 1u);
  const CommandResult dup = answer(core, command(2, 0, 0.5), 4);
  EXPECT_EQ(dup.kind, CommandResult::Kind::kRejected);
  ASSERT_TRUE(dup.rejection);
  EXPECT_EQ(dup.rejection->field, "index");
  EXPECT_EQ(driver.writes.size(), 1u);
}

TEST_F(LockstepCore, CommandsWithoutARunningTrialAreRejected) {
  const CommandResult r = answer(core, command(0, 0, 1.0), 1);
  EXPECT_EQ(r.kind, CommandResult::Kind::kRejected);
  ASSERT_TRUE(r.rejection);
  EXPECT_EQ(r.rejection->field, "trial");
  EXPECT_FALSE(core.nextSample(1).sample) << "no sensor data outside a trial";
  EXPECT_EQ(driver.reads, 0);
}

TEST_F(LockstepCore, MissingCommandAbortsTheTrial) {
  startTrial(core, 1, 100);
  for (std::uint32_t t = 0; t < 3; ++t) {
    ASSERT_TRUE(core.nextSample(200 + t).sample);
    ASSERT_EQ(answer(core, command(1, t, 1.0 + t), 300 + t).kind, CommandResult::Kind::kAccepted);
  }
  ASSERT_TRUE(core.nextSample(203).sample);
  ASSERT_TRUE(core.awaitingCommand());
  const int stops_before = driver.stops;
  const Publications out = core.commandTimeout(9000, 2.0);
  EXPECT_FALSE(core.running());
  EXPECT_EQ(core.phase(), ilc::PHASE_ABORTED);
  EXPECT_EQ(driver.stops, stops_before + 1) << "the actuator is switched off";
  ASSERT_TRUE(out.trial);
  const ilc::PlantTrial& rec = *out.trial;
  EXPECT_EQ(rec.outcome(), ilc::TRIAL_ABORTED);
  EXPECT_EQ(rec.trial(), 1);
  EXPECT_NE(rec.reason().to_string().find("no command for t = 3"), std::string::npos)
      << rec.reason().to_string();
  EXPECT_EQ(rec.start_ns(), 100u);
  EXPECT_EQ(rec.end_ns(), 9000u);
  // Vectors as far as they got: samples 0 .. 3, commands 0 .. 2.
  EXPECT_EQ(rec.theta_m(), (std::vector<double>{0.0, 0.01, 0.02, 0.03}));
  EXPECT_EQ(rec.arm_acc(), (std::vector<double>{0.0, -0.5, -1.0, -1.5}));
  EXPECT_EQ(rec.u(), (std::vector<double>{1.0, 2.0, 3.0}));
  ASSERT_EQ(out.states.size(), 1u);
  EXPECT_EQ(out.states[0].phase(), ilc::PHASE_ABORTED);
  EXPECT_EQ(out.states[0].index(), 3u);
  EXPECT_EQ(rec.attempt(), 1u);
  EXPECT_EQ(out.states[0].attempt(), 1u);
  // A late command for the aborted trial is refused.
  EXPECT_EQ(answer(core, command(1, 3, 0.0), 9001).kind, CommandResult::Kind::kRejected);
  // The trial is repeated as a new attempt: RESET (1, 2).
  startTrial(core, 1, 10000, 2);
  EXPECT_EQ(driver.resets, (std::vector<int>{1, 1}));
}

TEST_F(LockstepCore, AppliedInputIsWhatTheDriverApplied) {
  driver.limit = 2.0;
  startTrial(core, 0);
  Publications end;
  for (std::uint32_t t = 0;; ++t) {
    SampleResult s = core.nextSample(t);
    if (!s.out.empty()) {
      end = s.out;
      break;
    }
    ASSERT_EQ(answer(core, command(0, t, t % 2 ? 5.0 : -1.0), t).kind,
              CommandResult::Kind::kAccepted);
  }
  ASSERT_TRUE(end.trial);
  EXPECT_EQ(end.trial->u(), (std::vector<double>{-1.0, 2.0, -1.0, 2.0, -1.0}));
  EXPECT_EQ(end.trial->theta_m().size(), 6u);
}

TEST_F(LockstepCore, ControlMessagesAreValidated) {
  using Kind = ControlResult::Kind;
  // Another plant: ignored.
  EXPECT_EQ(core.onControl(control(ilc::TRIAL_RESET, 0, 5, 1, kPlant + 1), 0).kind,
            Kind::kOtherPlant);
  EXPECT_TRUE(driver.resets.empty());
  // START before RESET, wrong N, negative trial.
  ControlResult r = core.onControl(control(ilc::TRIAL_START, 0, 5), 0);
  EXPECT_EQ(r.kind, Kind::kRejected);
  ASSERT_TRUE(r.rejection);
  EXPECT_EQ(r.rejection->field, "trial");
  r = core.onControl(control(ilc::TRIAL_RESET, 0, 7), 0);
  EXPECT_EQ(r.kind, Kind::kRejected);
  ASSERT_TRUE(r.rejection);
  EXPECT_EQ(r.rejection->field, "samples");
  EXPECT_EQ(r.rejection->value, "7");
  r = core.onControl(control(ilc::TRIAL_RESET, -1, 5), 0);
  EXPECT_EQ(r.kind, Kind::kRejected);
  // Attempt 0: attempts start at 1 (RESET and START must carry one).
  for (const ilc::TrialCommandKind kind : {ilc::TRIAL_RESET, ilc::TRIAL_START}) {
    r = core.onControl(control(kind, 0, 5, 0), 0);
    EXPECT_EQ(r.kind, Kind::kRejected);
    ASSERT_TRUE(r.rejection);
    EXPECT_EQ(r.rejection->topic, "flexarm/trial_control");
    EXPECT_EQ(r.rejection->text(), "attempt = 0: attempts start at 1");
    EXPECT_TRUE(r.out.empty());
  }
  EXPECT_TRUE(driver.resets.empty());
  EXPECT_EQ(core.phase(), ilc::PHASE_IDLE);
  // RESET 0, then START 1: not reset for trial 1; START (0, 2): not reset for attempt 2.
  ASSERT_EQ(core.onControl(control(ilc::TRIAL_RESET, 0, 5), 0).kind, Kind::kReset);
  r = core.onControl(control(ilc::TRIAL_START, 1, 5), 0);
  EXPECT_EQ(r.kind, Kind::kRejected);
  ASSERT_TRUE(r.rejection);
  EXPECT_EQ(r.rejection->field, "trial");
  EXPECT_EQ(r.rejection->value, "1");
  EXPECT_EQ(core.phase(), ilc::PHASE_READY);
  r = core.onControl(control(ilc::TRIAL_START, 0, 5, 2), 0);
  EXPECT_EQ(r.kind, Kind::kRejected);
  ASSERT_TRUE(r.rejection);
  EXPECT_EQ(r.rejection->field, "attempt");
  EXPECT_EQ(r.rejection->value, "2");
  EXPECT_NE(r.rejection->why.find("READY trial 0 attempt 1"), std::string::npos)
      << r.rejection->why;
  EXPECT_EQ(core.phase(), ilc::PHASE_READY);
  EXPECT_EQ(core.attempt(), 1u);
  // START 0, and a duplicate START 0 while it runs: ignored.
  ASSERT_EQ(core.onControl(control(ilc::TRIAL_START, 0, 5), 0).kind, Kind::kStarted);
  r = core.onControl(control(ilc::TRIAL_START, 0, 5), 0);
  EXPECT_EQ(r.kind, Kind::kIgnored);
  EXPECT_TRUE(r.out.empty());
  EXPECT_TRUE(core.running());
  // ABORT for another trial: ignored; for this one: ends it.
  EXPECT_EQ(core.onControl(control(ilc::TRIAL_ABORT, 4, 5), 0).kind, Kind::kIgnored);
  ASSERT_TRUE(core.nextSample(0).sample);
  r = core.onControl(control(ilc::TRIAL_ABORT, 0, 5), 50);
  EXPECT_EQ(r.kind, Kind::kEnded);
  ASSERT_TRUE(r.out.trial);
  EXPECT_EQ(r.out.trial->outcome(), ilc::TRIAL_ABORTED);
  EXPECT_EQ(r.out.trial->reason().to_string(), "aborted by the supervisor");
  EXPECT_EQ(r.out.trial->theta_m().size(), 1u);
  EXPECT_FALSE(core.running());
}

// A command is malformed as a whole when any of its numbers is not finite: the plant applies
// u only, but u_fb and u_ilc say how u was made.
TEST_F(LockstepCore, CommandsWithANonFiniteComponentAreRejected) {
  startTrial(core, 1);
  ASSERT_TRUE(core.nextSample(1).sample);
  ilc::ActuatorCommand fb = command(1, 0, 0.5);
  fb.u_fb(kNaN);
  ilc::ActuatorCommand ff = command(1, 0, 0.5);
  ff.u_ilc(-std::numeric_limits<double>::infinity());
  const std::pair<ilc::ActuatorCommand, const char*> cases[] = {{fb, "u_fb"}, {ff, "u_ilc"}};
  for (const auto& [cmd, field] : cases) {
    const CommandResult r = answer(core, cmd, 2);
    EXPECT_EQ(r.kind, CommandResult::Kind::kRejected) << field;
    ASSERT_TRUE(r.rejection) << field;
    EXPECT_EQ(r.rejection->field, field);
    EXPECT_EQ(r.rejection->why, "not finite");
  }
  EXPECT_TRUE(driver.writes.empty());
  EXPECT_EQ(answer(core, command(1, 0, 0.5), 3).kind, CommandResult::Kind::kAccepted);
}

// Trials only move forward: RESET or START of an earlier trial is stale and leaves the running
// trial alone; RESET of the running attempt again (late, or a duplicate) changes nothing.
TEST_F(LockstepCore, ControlForAnEarlierTrialIsStale) {
  startTrial(core, 3);
  ASSERT_TRUE(core.nextSample(1).sample);
  for (const ilc::TrialCommandKind kind : {ilc::TRIAL_RESET, ilc::TRIAL_START}) {
    expectTrialRejected(core, control(kind, 2, 5), 2, "trial", "2",
                        "trial 2 attempt 1: stale: trial 3 attempt 1 is current");
  }
  EXPECT_TRUE(core.running());
  EXPECT_EQ(core.trial(), 3);
  EXPECT_EQ(driver.resets, std::vector<int>{3});
  expectIgnored(core, control(ilc::TRIAL_RESET, 3, 5), 3);
  EXPECT_TRUE(core.awaitingCommand());
  EXPECT_EQ(driver.resets, std::vector<int>{3}) << "the running attempt was not reset";
}

// A RESET of the next trial while a trial runs aborts it first: its record and ABORTED state
// carry its own trial and attempt, READY those of the RESET.
TEST_F(LockstepCore, ResetDuringATrialAbortsItFirst) {
  startTrial(core, 0);
  ASSERT_TRUE(core.nextSample(0).sample);
  const ControlResult r = core.onControl(control(ilc::TRIAL_RESET, 1, 5), 10);
  EXPECT_EQ(r.kind, ControlResult::Kind::kReset);
  ASSERT_TRUE(r.out.trial);
  EXPECT_EQ(r.out.trial->trial(), 0);
  EXPECT_EQ(r.out.trial->attempt(), 1u);
  EXPECT_EQ(r.out.trial->outcome(), ilc::TRIAL_ABORTED);
  EXPECT_FALSE(r.out.trial->reason().to_string().empty()) << "a reason for the log";
  ASSERT_EQ(r.out.states.size(), 2u);
  EXPECT_EQ(r.out.states[0].trial(), 0);
  EXPECT_EQ(r.out.states[0].attempt(), 1u);
  EXPECT_EQ(r.out.states[0].phase(), ilc::PHASE_ABORTED);
  EXPECT_EQ(r.out.states[1].trial(), 1);
  EXPECT_EQ(r.out.states[1].attempt(), 1u);
  EXPECT_EQ(r.out.states[1].phase(), ilc::PHASE_READY);
  EXPECT_EQ(core.trial(), 1);
}

// Every message of an attempt carries its number: here attempt 3 of trial 2 (the numbers may
// jump when the plant missed a repeat). TrialState READY, RUNNING and COMPLETED, each
// SensorSample and the PlantTrial say (2, 3), and the plant applies only commands of attempt 3.
TEST_F(LockstepCore, EveryMessageOfAnAttemptCarriesItsNumber) {
  startTrial(core, 2, 100, 3);
  Publications end;
  std::vector<double> applied;
  for (std::uint32_t t = 0;; ++t) {
    SampleResult s = core.nextSample(200 + t);
    ASSERT_TRUE(s.sample) << "t = " << t;
    EXPECT_EQ(s.sample->trial(), 2);
    EXPECT_EQ(s.sample->attempt(), 3u) << "t = " << t;
    if (!s.out.empty()) {
      end = s.out;
      break;
    }
    const CommandResult other = answer(core, command(2, t, 9.0, 1), 300 + t);
    EXPECT_EQ(other.kind, CommandResult::Kind::kRejected) << "t = " << t;
    ASSERT_TRUE(other.rejection);
    EXPECT_EQ(other.rejection->field, "attempt");
    EXPECT_EQ(other.rejection->value, "1");
    EXPECT_EQ(other.rejection->why, "attempt 3 of trial 2 is running");
    applied.push_back(0.5 * t);
    ASSERT_EQ(answer(core, command(2, t, 0.5 * t, 3), 300 + t).kind,
              CommandResult::Kind::kAccepted);
  }
  ASSERT_TRUE(end.trial);
  EXPECT_EQ(end.trial->trial(), 2);
  EXPECT_EQ(end.trial->attempt(), 3u);
  EXPECT_EQ(end.trial->outcome(), ilc::TRIAL_COMPLETED);
  EXPECT_EQ(end.trial->u(), applied);
  EXPECT_EQ(driver.writes, applied) << "no command of attempt 1 reached the actuator";
  ASSERT_EQ(end.states.size(), 1u);
  EXPECT_EQ(end.states[0].phase(), ilc::PHASE_COMPLETED);
  EXPECT_EQ(end.states[0].trial(), 2);
  EXPECT_EQ(end.states[0].attempt(), 3u);
}

// START must name the attempt the plant is READY for: of an earlier attempt it is stale, of a
// later one (whose RESET the plant has not seen) it is refused; neither starts anything.
TEST_F(LockstepCore, StartMustNameTheAttemptThePlantIsReadyFor) {
  using Kind = ControlResult::Kind;
  ASSERT_EQ(core.onControl(control(ilc::TRIAL_RESET, 1, 5, 2), 0).kind, Kind::kReset);
  expectTrialRejected(core, control(ilc::TRIAL_START, 1, 5, 1), 1, "attempt", "1",
                      "trial 1 attempt 1: stale: trial 1 attempt 2 is current");
  expectTrialRejected(core, control(ilc::TRIAL_START, 1, 5, 3), 2, "attempt", "3",
                      "trial 1 attempt 3: the plant is not reset for this attempt (READY trial 1 "
                      "attempt 2)");
  EXPECT_EQ(core.phase(), ilc::PHASE_READY);
  EXPECT_EQ(core.attempt(), 2u);
  EXPECT_FALSE(core.wantsSample());
  const ControlResult r = core.onControl(control(ilc::TRIAL_START, 1, 5, 2), 3);
  ASSERT_EQ(r.kind, Kind::kStarted);
  ASSERT_EQ(r.out.states.size(), 1u);
  EXPECT_EQ(r.out.states[0].attempt(), 2u);
  const SampleResult s = core.nextSample(4);
  ASSERT_TRUE(s.sample);
  EXPECT_EQ(s.sample->attempt(), 2u);
}

// RESET or START of the attempt last started, while it runs or after it ended, is late or a
// duplicate: ignored (a repeat is a new attempt, with its own RESET).
TEST_F(LockstepCore, ResetOrStartOfTheAttemptLastStartedIsIgnored) {
  startTrial(core, 4);
  ASSERT_TRUE(core.nextSample(10).sample);
  for (const ilc::TrialCommandKind kind : {ilc::TRIAL_RESET, ilc::TRIAL_START}) {
    expectIgnored(core, control(kind, 4, 5), 11);
    EXPECT_TRUE(core.awaitingCommand());
    EXPECT_EQ(core.index(), 0u);
  }
  Publications end;
  for (std::uint32_t t = 0; t < 5; ++t) {
    ASSERT_EQ(answer(core, command(4, t, 1.0), 20 + t).kind, CommandResult::Kind::kAccepted);
    SampleResult s = core.nextSample(30 + t);
    ASSERT_TRUE(s.sample);
    if (t == 4) end = s.out;
  }
  ASSERT_TRUE(end.trial);
  EXPECT_EQ(end.trial->outcome(), ilc::TRIAL_COMPLETED);
  EXPECT_EQ(end.trial->theta_m().size(), 6u) << "the late RESET and START restarted nothing";
  for (const ilc::TrialCommandKind kind : {ilc::TRIAL_RESET, ilc::TRIAL_START}) {
    expectIgnored(core, control(kind, 4, 5), 40);
    EXPECT_EQ(core.phase(), ilc::PHASE_COMPLETED);
  }
  EXPECT_EQ(driver.resets, std::vector<int>{4});
  // The repeat: attempt 2.
  startTrial(core, 4, 50, 2);
  EXPECT_EQ(driver.resets, (std::vector<int>{4, 4}));
}

// RESET of a newer attempt at the running trial (the supervisor repeats it) aborts the running
// attempt, whose record and ABORTED state carry the old attempt, and readies the new one; the
// old attempt's commands are refused from then on.
TEST_F(LockstepCore, ResetOfANewerAttemptAbortsTheRunningOneAndReadiesIt) {
  startTrial(core, 1, 100);
  for (std::uint32_t t = 0; t < 2; ++t) {
    ASSERT_TRUE(core.nextSample(200 + t).sample);
    ASSERT_EQ(answer(core, command(1, t, 1.0), 300 + t).kind, CommandResult::Kind::kAccepted);
  }
  ASSERT_TRUE(core.nextSample(202).sample);
  const int stops = driver.stops;
  const ControlResult r = core.onControl(control(ilc::TRIAL_RESET, 1, 5, 2), 400);
  EXPECT_EQ(r.kind, ControlResult::Kind::kReset);
  EXPECT_FALSE(r.rejection);
  EXPECT_EQ(driver.stops, stops + 1);
  ASSERT_TRUE(r.out.trial);
  EXPECT_EQ(r.out.trial->trial(), 1);
  EXPECT_EQ(r.out.trial->attempt(), 1u);
  EXPECT_EQ(r.out.trial->outcome(), ilc::TRIAL_ABORTED);
  EXPECT_EQ(r.out.trial->theta_m().size(), 3u);
  EXPECT_EQ(r.out.trial->u(), (std::vector<double>{1.0, 1.0}));
  EXPECT_EQ(r.out.trial->end_ns(), 400u);
  ASSERT_EQ(r.out.states.size(), 2u);
  EXPECT_EQ(r.out.states[0].phase(), ilc::PHASE_ABORTED);
  EXPECT_EQ(r.out.states[0].trial(), 1);
  EXPECT_EQ(r.out.states[0].attempt(), 1u);
  EXPECT_EQ(r.out.states[0].index(), 2u);
  EXPECT_EQ(r.out.states[1].phase(), ilc::PHASE_READY);
  EXPECT_EQ(r.out.states[1].trial(), 1);
  EXPECT_EQ(r.out.states[1].attempt(), 2u);
  EXPECT_EQ(r.out.states[1].index(), 0u);
  EXPECT_EQ(core.phase(), ilc::PHASE_READY);
  EXPECT_EQ(core.attempt(), 2u);
  EXPECT_EQ(driver.resets, (std::vector<int>{1, 1}));

  ASSERT_EQ(core.onControl(control(ilc::TRIAL_START, 1, 5, 2), 500).kind,
            ControlResult::Kind::kStarted);
  const SampleResult s = core.nextSample(600);
  ASSERT_TRUE(s.sample);
  EXPECT_EQ(s.sample->attempt(), 2u);
  EXPECT_EQ(s.sample->index(), 0u);
  const CommandResult old = answer(core, command(1, 0, 1.0, 1), 601);
  EXPECT_EQ(old.kind, CommandResult::Kind::kRejected);
  ASSERT_TRUE(old.rejection);
  EXPECT_EQ(old.rejection->field, "attempt");
  EXPECT_EQ(old.rejection->value, "1");
  EXPECT_EQ(answer(core, command(1, 0, -1.0, 2), 602).kind, CommandResult::Kind::kAccepted);
  EXPECT_EQ(driver.writes, (std::vector<double>{1.0, 1.0, -1.0}));
}

// While attempt 2 of trial 1 runs: RESET of attempt 1 is stale (rejected, nothing changes);
// STOP and ABORT of another attempt change nothing; ABORT of attempt 2 ends it.
TEST_F(LockstepCore, ControlOfAnEarlierOrAnotherAttemptChangesNothing) {
  using Kind = ControlResult::Kind;
  startTrial(core, 1, 100, 2);
  ASSERT_TRUE(core.nextSample(101).sample);
  const int stops = driver.stops;
  expectTrialRejected(core, control(ilc::TRIAL_RESET, 1, 5, 1), 102, "attempt", "1",
                      "trial 1 attempt 1: stale: trial 1 attempt 2 is current");
  for (const ilc::TrialCommandKind kind : {ilc::TRIAL_STOP, ilc::TRIAL_ABORT}) {
    for (const std::uint32_t attempt : {0u, 1u, 3u}) {
      expectIgnored(core, control(kind, 1, 5, attempt), 103);
    }
  }
  EXPECT_TRUE(core.awaitingCommand());
  EXPECT_EQ(core.attempt(), 2u);
  EXPECT_EQ(driver.stops, stops);
  EXPECT_EQ(driver.resets, std::vector<int>{1});
  ASSERT_EQ(answer(core, command(1, 0, 0.25, 2), 104).kind, CommandResult::Kind::kAccepted);

  const ControlResult r = core.onControl(control(ilc::TRIAL_ABORT, 1, 5, 2), 105);
  EXPECT_EQ(r.kind, Kind::kEnded);
  ASSERT_TRUE(r.out.trial);
  EXPECT_EQ(r.out.trial->attempt(), 2u);
  EXPECT_EQ(r.out.trial->reason().to_string(), "aborted by the supervisor");
  ASSERT_EQ(r.out.states.size(), 1u);
  EXPECT_EQ(r.out.states[0].attempt(), 2u);
  EXPECT_EQ(r.out.states[0].phase(), ilc::PHASE_ABORTED);
  // Afterwards: attempt 1 is still stale, attempt 2 (the one last started) is over, and
  // attempt 3 is the repeat.
  EXPECT_EQ(core.onControl(control(ilc::TRIAL_RESET, 1, 5, 1), 106).kind, Kind::kRejected);
  EXPECT_EQ(core.onControl(control(ilc::TRIAL_RESET, 1, 5, 2), 107).kind, Kind::kIgnored);
  EXPECT_EQ(core.phase(), ilc::PHASE_ABORTED);
  startTrial(core, 1, 108, 3);
}

TEST_F(LockstepCore, ExperimentDoneEndsARunningTrial) {
  startTrial(core, 0);
  ASSERT_TRUE(core.nextSample(0).sample);
  // EXPERIMENT_DONE is not of an attempt: attempt 0 is well formed.
  const ControlResult r = core.onControl(control(ilc::EXPERIMENT_DONE, 20, 5, 0), 10);
  EXPECT_EQ(r.kind, ControlResult::Kind::kExperimentDone);
  EXPECT_TRUE(core.experimentDone());
  ASSERT_TRUE(r.out.trial);
  EXPECT_EQ(r.out.trial->outcome(), ilc::TRIAL_ABORTED);
  EXPECT_GE(driver.stops, 1);
}

TEST_F(LockstepCore, DriverFailuresAbortWithTheirMessage) {
  driver.fail_reset = true;
  ControlResult r = core.onControl(control(ilc::TRIAL_RESET, 0, 5), 0);
  EXPECT_EQ(r.kind, ControlResult::Kind::kRejected);
  ASSERT_TRUE(r.rejection);
  EXPECT_NE(r.rejection->why.find("homing switch not found"), std::string::npos);
  ASSERT_EQ(r.out.states.size(), 1u);
  EXPECT_EQ(r.out.states[0].phase(), ilc::PHASE_IDLE);
  driver.fail_reset = false;

  // The attempt never started: its RESET again homes the plant.
  startTrial(core, 0);
  ASSERT_TRUE(core.nextSample(0).sample);
  driver.fail_write = true;
  CommandResult c = answer(core, command(0, 0, 1.0), 1);
  ASSERT_TRUE(c.out.trial);
  EXPECT_NE(c.out.trial->reason().to_string().find("amplifier fault"), std::string::npos);
  EXPECT_EQ(c.out.trial->attempt(), 1u);
  EXPECT_FALSE(core.running());
  driver.fail_write = false;

  driver.fail_read_at = 1;
  startTrial(core, 0, 1000, 2);
  ASSERT_TRUE(core.nextSample(0).sample);
  ASSERT_EQ(answer(core, command(0, 0, 1.0, 2), 1).kind, CommandResult::Kind::kAccepted);
  const SampleResult s = core.nextSample(2);
  EXPECT_FALSE(s.sample);
  ASSERT_TRUE(s.out.trial);
  EXPECT_NE(s.out.trial->reason().to_string().find("encoder timeout"), std::string::npos);
  EXPECT_EQ(s.out.trial->attempt(), 2u);
  EXPECT_EQ(s.out.trial->theta_m().size(), 1u);
}

// Trial after trial on the simulated rig: each RESET restarts from rest with trial k's noise.
TEST(PlantCore, ServesTrialAfterTrial) {
  const ExperimentConfig cfg = paperConfig();
  SimulatedPlantDriver driver(cfg.simulator, cfg.sample_time);
  const int n = 20;
  PlantCore core(settings(n), driver);
  std::vector<ilc::PlantTrial> records;
  for (std::int32_t k = 0; k < 3; ++k) {
    startTrial(core, k);
    for (std::uint32_t t = 0;; ++t) {
      SampleResult s = core.nextSample(t);
      ASSERT_TRUE(s.sample);
      if (s.out.trial) {
        records.push_back(*s.out.trial);
        break;
      }
      ASSERT_EQ(answer(core, command(k, t, 1.0), t).kind, CommandResult::Kind::kAccepted);
    }
  }
  ASSERT_EQ(records.size(), 3u);
  for (std::int32_t k = 0; k < 3; ++k) {
    EXPECT_EQ(records[k].trial(), k);
    EXPECT_EQ(records[k].outcome(), ilc::TRIAL_COMPLETED);
    EXPECT_EQ(records[k].theta_m()[0], 0.0) << "each trial starts at rest";
  }
  // Same inputs, different noise streams: the accelerometer records differ; the encoders see
  // the same (noise-free) trajectory, so they read the same.
  EXPECT_NE(records[0].arm_acc(), records[1].arm_acc());
  EXPECT_EQ(records[0].theta_m(), records[1].theta_m());
}

// A command answers the sample it was computed from: the controller's stale-timeout 0 V
// (sensor_stamp_ns = 0) or a command computed from another sample is never applied in its
// place, so a slow machine cannot change a lockstep trial.
TEST_F(LockstepCore, ACommandThatAnswersNoSampleIsRejected) {
  startTrial(core, 2);
  ASSERT_TRUE(core.nextSample(41).sample);
  ASSERT_EQ(core.sampleStamp(), 41u);
  for (const std::uint64_t stamp : {std::uint64_t{0}, std::uint64_t{40}}) {
    ilc::ActuatorCommand stale = command(2, 0, 0.0);
    stale.sensor_stamp_ns(stamp);
    const CommandResult r = core.onCommand(stale, 42);
    EXPECT_EQ(r.kind, CommandResult::Kind::kRejected) << stamp;
    ASSERT_TRUE(r.rejection);
    EXPECT_EQ(r.rejection->field, "sensor_stamp_ns");
    EXPECT_EQ(r.rejection->value, std::to_string(stamp));
    EXPECT_NE(r.rejection->why.find("41"), std::string::npos) << r.rejection->why;
    EXPECT_TRUE(core.awaitingCommand());
  }
  EXPECT_TRUE(driver.writes.empty());
  EXPECT_EQ(answer(core, command(2, 0, 0.7), 43).kind, CommandResult::Kind::kAccepted);
  EXPECT_EQ(driver.writes, std::vector<double>{0.7});
}

class RealtimeCore : public ::testing::Test {
 protected:
  FakeDriver driver;
  PlantCore core{settings(4, ClockMode::Realtime), driver};
};

TEST_F(RealtimeCore, MissHoldsThePreviousCommandAndIsCounted) {
  startTrial(core, 0);
  // t = 0: no command by the apply point: 0 V (nothing to hold yet), one miss.
  ASSERT_TRUE(core.nextSample(0).sample);
  ApplyResult a = core.applyPoint(1);
  EXPECT_TRUE(a.missed);
  EXPECT_EQ(a.applied, 0.0);
  // t = 1: command 1.5 accepted, held until the apply point, then applied.
  ASSERT_TRUE(core.nextSample(2).sample);
  ASSERT_EQ(answer(core, command(0, 1, 1.5), 3).kind, CommandResult::Kind::kAccepted);
  EXPECT_TRUE(core.hasHeldCommand());
  EXPECT_EQ(driver.writes.size(), 1u) << "not written before the apply point";
  const CommandResult dup = answer(core, command(0, 1, -3.0), 3);
  EXPECT_EQ(dup.kind, CommandResult::Kind::kRejected) << "one command per index";
  a = core.applyPoint(4);
  EXPECT_FALSE(a.missed);
  EXPECT_EQ(a.applied, 1.5);
  // A late command for t = 1 after its apply point: refused.
  EXPECT_EQ(answer(core, command(0, 1, 2.0), 5).kind, CommandResult::Kind::kRejected);
  // t = 2: miss, 1.5 held.
  ASSERT_TRUE(core.nextSample(6).sample);
  a = core.applyPoint(7);
  EXPECT_TRUE(a.missed);
  EXPECT_EQ(a.applied, 1.5);
  // t = 3: command -2.
  ASSERT_TRUE(core.nextSample(8).sample);
  ASSERT_EQ(answer(core, command(0, 3, -2.0), 9).kind, CommandResult::Kind::kAccepted);
  a = core.applyPoint(10);
  EXPECT_FALSE(a.missed);
  EXPECT_EQ(core.missedCommands(), 2u);
  // t = 4 = N: the trial completes with the misses in its record.
  const SampleResult last = core.nextSample(11);
  ASSERT_TRUE(last.sample);
  ASSERT_TRUE(last.out.trial);
  EXPECT_EQ(last.out.trial->outcome(), ilc::TRIAL_COMPLETED);
  EXPECT_EQ(last.out.trial->missed_commands(), 2u);
  EXPECT_EQ(last.out.trial->u(), (std::vector<double>{0.0, 1.5, 1.5, -2.0}));
  EXPECT_EQ(driver.writes, (std::vector<double>{0.0, 1.5, 1.5, -2.0}));
}

TEST_F(RealtimeCore, ACommandThatAnswersNoSampleIsAMiss) {
  startTrial(core, 0);
  ASSERT_TRUE(core.nextSample(10).sample);
  ilc::ActuatorCommand stale = command(0, 0, 3.0);
  stale.sensor_stamp_ns(0);
  EXPECT_EQ(core.onCommand(stale, 11).kind, CommandResult::Kind::kRejected);
  EXPECT_FALSE(core.hasHeldCommand());
  const ApplyResult a = core.applyPoint(12);
  EXPECT_TRUE(a.missed);
  EXPECT_EQ(a.applied, 0.0);
}

// Two missed commands in a row (the controller gone): 0 V at the second, the trial aborted.
TEST(PlantCore, RealtimeTwoMissesInARowAbortWithZeroVolts) {
  FakeDriver driver;
  PlantCoreSettings st = settings(6, ClockMode::Realtime);
  st.max_missed_in_row = 2;
  PlantCore core(st, driver);
  startTrial(core, 0);
  ASSERT_TRUE(core.nextSample(0).sample);
  ASSERT_EQ(answer(core, command(0, 0, 1.5), 1).kind, CommandResult::Kind::kAccepted);
  EXPECT_FALSE(core.applyPoint(2).missed);
  ASSERT_TRUE(core.nextSample(3).sample);
  ApplyResult a = core.applyPoint(4);  // one miss: 1.5 V held
  EXPECT_TRUE(a.missed);
  EXPECT_TRUE(a.out.empty());
  EXPECT_EQ(a.applied, 1.5);
  ASSERT_TRUE(core.nextSample(5).sample);
  ASSERT_EQ(answer(core, command(0, 2, 1.0), 6).kind, CommandResult::Kind::kAccepted);
  EXPECT_FALSE(core.applyPoint(7).missed);  // a command again: the run of misses starts over
  ASSERT_TRUE(core.nextSample(8).sample);
  EXPECT_TRUE(core.applyPoint(9).out.empty());
  ASSERT_TRUE(core.nextSample(10).sample);
  a = core.applyPoint(11);  // the second miss in a row
  EXPECT_TRUE(a.missed);
  ASSERT_TRUE(a.out.trial);
  EXPECT_EQ(a.out.trial->outcome(), ilc::TRIAL_ABORTED);
  EXPECT_NE(a.out.trial->reason().to_string().find("2 samples in a row"), std::string::npos)
      << a.out.trial->reason().to_string();
  EXPECT_EQ(driver.writes, (std::vector<double>{1.5, 1.5, 1.0, 1.0, 0.0}));
  EXPECT_FALSE(core.running());
}

TEST(PlantCoreSettings, RejectsBadSampleCounts) {
  FakeDriver driver;
  EXPECT_THROW(PlantCore(settings(0), driver), std::invalid_argument);
  EXPECT_THROW(PlantCore(settings(65536), driver), std::invalid_argument);
  EXPECT_NO_THROW(PlantCore(settings(65535), driver));
  PlantCoreSettings s = settings(5);
  s.identification_samples = 65536;
  EXPECT_THROW(PlantCore(s, driver), std::invalid_argument);
  s.identification_samples = -1;
  EXPECT_THROW(PlantCore(s, driver), std::invalid_argument);
}

// The identification trial (kIdentificationTrial = -1) runs with its own sample count, here 12
// against N = 5 for the learning trials, and the learning trials run as before afterwards.
TEST(PlantCore, RunsTheIdentificationTrialWithItsOwnSampleCount) {
  using Kind = ControlResult::Kind;
  FakeDriver driver;
  PlantCoreSettings s = settings(5);
  s.identification_samples = 12;
  PlantCore core(s, driver);
  ControlResult r = core.onControl(control(ilc::TRIAL_RESET, kIdentificationTrial, 5), 0);
  EXPECT_EQ(r.kind, Kind::kRejected);
  ASSERT_TRUE(r.rejection);
  EXPECT_EQ(r.rejection->field, "samples");
  EXPECT_NE(r.rejection->why.find("N = 12 for the identification trial"), std::string::npos)
      << r.rejection->why;
  EXPECT_EQ(core.onControl(control(ilc::TRIAL_RESET, -2, 12), 0).kind, Kind::kRejected);
  ASSERT_EQ(core.onControl(control(ilc::TRIAL_RESET, kIdentificationTrial, 12), 0).kind,
            Kind::kReset);
  EXPECT_EQ(driver.resets, std::vector<int>{kIdentificationTrial});
  EXPECT_EQ(core.trialSamples(), 12);
  ASSERT_EQ(core.onControl(control(ilc::TRIAL_START, kIdentificationTrial, 12), 0).kind,
            Kind::kStarted);
  SampleResult last;
  for (std::uint32_t t = 0; t <= 12; ++t) {
    last = core.nextSample(t);
    ASSERT_TRUE(last.sample);
    EXPECT_EQ(last.sample->trial(), kIdentificationTrial);
    if (t < 12) {
      ASSERT_EQ(answer(core, command(kIdentificationTrial, t, 0.5 * t), t).kind,
                CommandResult::Kind::kAccepted);
    }
  }
  ASSERT_TRUE(last.out.trial);
  EXPECT_EQ(last.out.trial->outcome(), ilc::TRIAL_COMPLETED);
  EXPECT_EQ(last.out.trial->trial(), kIdentificationTrial);
  EXPECT_EQ(last.out.trial->theta_m().size(), 13u);
  EXPECT_EQ(last.out.trial->u().size(), 12u);
  ASSERT_EQ(last.out.states.size(), 1u);
  EXPECT_EQ(last.out.states[0].index(), 12u);
  // Then trial 0 with N = 5, as usual.
  startTrial(core, 0);
  EXPECT_EQ(core.trialSamples(), 5);
  for (std::uint32_t t = 0; t < 5; ++t) {
    ASSERT_TRUE(core.nextSample(t).sample);
    ASSERT_EQ(answer(core, command(0, t, 1.0), t).kind, CommandResult::Kind::kAccepted);
  }
  last = core.nextSample(5);
  ASSERT_TRUE(last.out.trial);
  EXPECT_EQ(last.out.trial->theta_m().size(), 6u);
  // Without an identification sample count the plant refuses trial -1.
  FakeDriver plain_driver;
  PlantCore plain(settings(5), plain_driver);
  r = plain.onControl(control(ilc::TRIAL_RESET, kIdentificationTrial, 12), 0);
  EXPECT_EQ(r.kind, Kind::kRejected);
  ASSERT_TRUE(r.rejection);
  EXPECT_EQ(r.rejection->field, "trial");
}

// Expected values from the mapping's definition: 1024 of 4096 counts is a quarter turn.
TEST(RigIoMapping, ConvertsRawIoToSiUnits) {
  RigIoMapping m;
  m.motor_counts_per_rev = 4096;
  m.arm_counts_per_rev = 2048;
  m.arm_sign = -1.0;
  EXPECT_NEAR(m.motorAngle(1024), kPi / 2, 1e-15);
  EXPECT_NEAR(m.motorAngle(-4096), -2 * kPi, 1e-15);
  EXPECT_NEAR(m.armAngle(512), -kPi / 2, 1e-15);
  m.gear_on_encoder = 5.0;  // encoder on the load shaft: theta_m = r * load angle
  EXPECT_NEAR(m.motorAngle(1024), 5 * kPi / 2, 1e-14);
  // Accelerometer: 0.2 V/(m/s^2) at 0.15 m: gain 1 / (0.2 * 0.15) = 33.33 rad/s^2 per V.
  m.accel_gain = 1.0 / (0.2 * 0.15);
  m.accel_offset_v = 2.5;
  EXPECT_NEAR(m.armAcceleration(2.5), 0.0, 1e-15);
  EXPECT_NEAR(m.armAcceleration(2.8), 0.3 / 0.03, 1e-12);
  // Amplifier: gain 3 (motor volts per DAC volt), limit 10 V at the motor.
  m.amplifier_gain = 3.0;
  m.amplifier_limit_v = 10.0;
  EXPECT_NEAR(m.dacVolts(6.0), 2.0, 1e-15);
  EXPECT_NEAR(m.dacVolts(25.0), 10.0 / 3.0, 1e-15);
  EXPECT_NEAR(m.motorVolts(m.dacVolts(-25.0)), -10.0, 1e-14);
  EXPECT_NO_THROW(m.validate());
  m.motor_sign = 0.5;
  EXPECT_THROW(m.validate(), std::invalid_argument);
  m.motor_sign = 1.0;
  m.amplifier_limit_v = 0.0;
  EXPECT_THROW(m.validate(), std::invalid_argument);
}

TEST(SimulatedPlantDriver, IsTheRigSimulator) {
  const ExperimentConfig cfg = paperConfig();
  SimulatedPlantDriver driver(cfg.simulator, cfg.sample_time);
  RigSimulator sim(cfg.simulator, cfg.sample_time);
  EXPECT_TRUE(driver.advancesOnWrite());
  driver.reset(5);
  sim.reset(5);
  for (int t = 0; t < 50; ++t) {
    const PlantReading r = driver.read();
    const RigMeasurement m = sim.measure();
    EXPECT_EQ(r.theta_m, m.theta_m);
    EXPECT_EQ(r.arm_acc, m.arm_acc);
    EXPECT_EQ(r.theta_a_encoder, m.theta_a_encoder);
    EXPECT_EQ(driver.write(12.0), cfg.simulator.u_max);  // saturated
    sim.apply(12.0);
  }
  EXPECT_THROW(driver.write(kNaN), std::runtime_error);
  EXPECT_NE(driver.describe().find("seed"), std::string::npos);
}

}  // namespace
}  // namespace flexarm::plant
