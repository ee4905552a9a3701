// ControllerCore without DDS: its commands against a direct LqgController run on the same
// samples, clamping, every rejection, the stale-data command, and trial resets.
#include "controller/controller_core.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include "config/experiment_config.hpp"
#include "control/lqg.hpp"
#include "protocol/trial_control.hpp"
#include "reference/s_curve.hpp"

namespace flexarm::controller {
namespace {

constexpr std::uint32_t kPlant = 3;
constexpr double kPi = 3.14159265358979323846;

class ControllerCoreTest : public ::testing::Test {
 protected:
  ControllerCoreTest()
      : cfg_(loadExperimentConfig(FLEXARM_SOURCE_DIR "/deploy/config/paper.yaml")),
        n_(static_cast<std::uint32_t>(cfg_.trialSamples())),
        ref_(sampleSCurve(cfg_.reference, cfg_.sample_time).angle) {}

  // A feed-forward input well inside +-u_max: 2 sin(2 pi t / N) [V].
  std::vector<double> smoothInput() const {
    std::vector<double> u(n_);
    for (std::uint32_t t = 0; t < n_; ++t) u[t] = 2.0 * std::sin(2.0 * kPi * t / n_);
    return u;
  }

  ilc::IlcInput input(std::int32_t iteration, std::vector<double> u) const {
    ilc::IlcInput in;
    in.plant_id(kPlant);
    in.iteration(iteration);
    in.sample_time(cfg_.sample_time);
    in.u(std::move(u));
    return in;
  }

  // A motor angle near the reference (motor side: r times the arm reference) with a ripple,
  // so that the observer's innovation is never zero.
  double thetaM(std::uint32_t t) const {
    return cfg_.model.r * ref_(t) * 0.97 + 2e-3 * std::sin(0.37 * t);
  }

  // Sample t of attempt 1 of `trial`, stamped 1 ms * t + 17 ns (ofAttempt() for another).
  ilc::SensorSample sample(std::int32_t trial, std::uint32_t t, double theta_m) const {
    ilc::SensorSample s;
    s.plant_id(kPlant);
    s.trial(trial);
    s.attempt(1);
    s.index(t);
    s.stamp_ns(1'000'000ull * t + 17);
    s.theta_m(theta_m);
    s.arm_acc(0.1);
    s.theta_a_encoder(0.2);
    return s;
  }

  ilc::SensorSample sample(std::int32_t trial, std::uint32_t t) const {
    return sample(trial, t, thetaM(t));
  }

  // The same sample of another attempt (same stamp: the attempt number decides, not a stamp).
  static ilc::SensorSample ofAttempt(std::uint32_t a, ilc::SensorSample s) {
    s.attempt(a);
    return s;
  }

  ilc::TrialControl control(std::int32_t trial, ilc::TrialCommandKind kind,
                            std::uint32_t attempt = 1) const {
    return protocol::trialControl(kPlant, protocol::AttemptId{trial, attempt}, kind, n_);
  }

  LqgController directLqg() const {
    return LqgController(designLqg(cfg_.model, cfg_.sample_time, cfg_.lqg));
  }

  void expectRejected(const ControllerCore& core, const std::string& field) const {
    EXPECT_EQ(core.lastDisposition(), Disposition::kRejected);
    EXPECT_EQ(core.lastRejection().field, field) << core.lastRejection().why;
  }

  // Takes the finished trial's summary and checks it is of `trial` and `attempt`, with every
  // sample 0 .. N-1 answered and none lost.
  TrialSummary takeCompleteTrial(ControllerCore& core, std::int32_t trial,
                                 std::uint32_t attempt) const {
    const std::optional<TrialSummary> summary = core.takeFinishedTrial();
    EXPECT_TRUE(summary) << "no finished trial";
    if (!summary) return TrialSummary{};
    EXPECT_EQ(summary->trial, trial);
    EXPECT_EQ(summary->attempt, attempt);
    EXPECT_EQ(summary->answered, n_);
    EXPECT_EQ(summary->lost, 0u);
    return *summary;
  }

  ExperimentConfig cfg_;
  std::uint32_t n_;
  Eigen::VectorXd ref_;
};

// The reference run: LqgController::step on the same theta_m, ref and u_ilc, sample by
// sample, then u = clamp(u_fb + u_ilc). Same operations in the same order, so the numbers
// must agree exactly (EXPECT_EQ on doubles).
TEST_F(ControllerCoreTest, CommandsOfATrialEqualADirectLqgRun) {
  ControllerCore core(cfg_, kPlant);
  const std::vector<double> u_ilc = smoothInput();
  ASSERT_EQ(core.onIlcInput(input(0, u_ilc)), Disposition::kUsed);
  ASSERT_EQ(core.onControl(control(0, ilc::TRIAL_RESET)), Disposition::kUsed);
  LqgController direct = directLqg();
  for (std::uint32_t t = 0; t < n_; ++t) {
    const std::optional<ilc::ActuatorCommand> cmd = core.onSensor(sample(0, t), 5'000 + t);
    ASSERT_TRUE(cmd) << "t = " << t << ": " << core.lastRejection().why;
    const LqgController::Step want = direct.step(thetaM(t), ref_(t), u_ilc[t]);
    ASSERT_TRUE(want.ok);
    EXPECT_EQ(cmd->plant_id(), kPlant);
    EXPECT_EQ(cmd->trial(), 0);
    EXPECT_EQ(cmd->attempt(), 1u);
    EXPECT_EQ(cmd->index(), t);
    EXPECT_EQ(cmd->sensor_stamp_ns(), 1'000'000ull * t + 17);
    EXPECT_EQ(cmd->u_fb(), want.u_fb) << "t = " << t;
    EXPECT_EQ(cmd->u_ilc(), u_ilc[t]);
    EXPECT_EQ(cmd->u(),
              std::clamp(want.u_fb + u_ilc[t], -cfg_.controller.u_max, cfg_.controller.u_max));
  }
  // Sample N ends the trial and is not answered.
  EXPECT_FALSE(core.onSensor(sample(0, n_), 9'000));
  EXPECT_EQ(core.lastDisposition(), Disposition::kUsed);
  EXPECT_FALSE(takeCompleteTrial(core, 0, 1).zero_input);
  EXPECT_FALSE(core.takeTrialWithoutInput());
}

// u_ilc = +-u_max (allowed) and a motor angle far on the other side of the reference, so the
// feedback pushes further out: u is clamped to +-u_max while u_fb is reported unclamped and
// equal to the direct LQG's.
TEST_F(ControllerCoreTest, ClampsTheCommandToUMax) {
  const double u_max = cfg_.controller.u_max;
  cfg_.controller.du_max = 2.0 * u_max;  // the u_max clamp alone: no rate limit binds
  for (const double sign : {1.0, -1.0}) {
    ControllerCore core(cfg_, kPlant);
    ASSERT_EQ(core.onIlcInput(input(0, std::vector<double>(n_, sign * u_max))), Disposition::kUsed);
    LqgController direct = directLqg();
    std::uint32_t clamped = 0;
    for (std::uint32_t t = 0; t < 20; ++t) {
      const double theta_m = -sign * 2.0;  // [rad]: feedback of the sign of the input
      const std::optional<ilc::ActuatorCommand> cmd = core.onSensor(sample(0, t, theta_m), t);
      ASSERT_TRUE(cmd);
      const LqgController::Step want = direct.step(theta_m, ref_(t), sign * u_max);
      EXPECT_EQ(cmd->u_fb(), want.u_fb);
      EXPECT_EQ(cmd->u_ilc(), sign * u_max);
      if (sign * want.u_fb > 0.0) {
        EXPECT_EQ(cmd->u(), sign * u_max) << "t = " << t;
        ++clamped;
      }
      EXPECT_LE(std::abs(cmd->u()), u_max);
    }
    EXPECT_GT(clamped, 10u) << "the set-up must drive the command into the clamp";
  }
}

TEST_F(ControllerCoreTest, RejectsNonFiniteMotorAngleAndKeepsTheObserver) {
  ControllerCore core(cfg_, kPlant);
  LqgController direct = directLqg();
  for (std::uint32_t t = 0; t < 3; ++t) {
    ASSERT_TRUE(core.onSensor(sample(0, t), t));
    direct.step(thetaM(t), ref_(t), 0.0);
  }
  const double bad[] = {std::numeric_limits<double>::quiet_NaN(),
                        std::numeric_limits<double>::infinity(),
                        -std::numeric_limits<double>::infinity()};
  for (const double v : bad) {
    EXPECT_FALSE(core.onSensor(sample(0, 3, v), 3));
    expectRejected(core, "theta_m");
    EXPECT_NE(core.lastRejection().value.find(std::isnan(v) ? "nan" : "inf"), std::string::npos)
        << core.lastRejection().value;
  }
  // The rejected samples did not touch the observer: sample 3 is still answered exactly.
  const std::optional<ilc::ActuatorCommand> cmd = core.onSensor(sample(0, 3), 3);
  ASSERT_TRUE(cmd);
  EXPECT_EQ(cmd->u_fb(), direct.step(thetaM(3), ref_(3), 0.0).u_fb);
}

TEST_F(ControllerCoreTest, IgnoresOtherPlantsWithoutRejecting) {
  ControllerCore core(cfg_, kPlant);
  ilc::SensorSample s = sample(0, 0);
  s.plant_id(kPlant + 1);
  EXPECT_FALSE(core.onSensor(s, 0));
  EXPECT_EQ(core.lastDisposition(), Disposition::kIgnored);
  ilc::IlcInput in = input(0, smoothInput());
  in.plant_id(kPlant + 1);
  EXPECT_EQ(core.onIlcInput(in), Disposition::kIgnored);
  EXPECT_EQ(core.readyTrial(), -1);
  ilc::TrialControl c = control(0, ilc::EXPERIMENT_DONE);
  c.plant_id(kPlant + 1);
  EXPECT_EQ(core.onControl(c), Disposition::kIgnored);
  EXPECT_FALSE(core.experimentDone());
  EXPECT_EQ(core.ignoredCount(), 3u);
}

// Following trial 4: samples of earlier trials are stale (ignored, counted), a sample more
// than one trial ahead is rejected (the controller can follow a sample 0 of the next trial
// only), and once trial 5 began with its sample 0, trial 4's samples are stale in turn.
TEST_F(ControllerCoreTest, RejectsTrialsOtherThanTheCurrentOrNext) {
  ControllerCore core(cfg_, kPlant);
  ASSERT_EQ(core.onControl(control(4, ilc::TRIAL_RESET)), Disposition::kUsed);
  for (const std::int32_t k : {2, 3}) {
    EXPECT_FALSE(core.onSensor(sample(k, 0), 0));
    EXPECT_EQ(core.lastDisposition(), Disposition::kIgnored) << "trial " << k;
  }
  EXPECT_EQ(core.follower().count(protocol::Follow::kStale), 2u);
  for (const std::int32_t k : {6, 7}) {
    EXPECT_FALSE(core.onSensor(sample(k, 0), 0));
    expectRejected(core, "trial");
    EXPECT_EQ(core.lastRejection().value, std::to_string(k));
    EXPECT_EQ(core.lastRejection().why, "more than one trial ahead of trial 4 attempt 1");
  }
  EXPECT_EQ(core.follower().count(protocol::Follow::kAhead), 2u);
  EXPECT_EQ(core.currentTrial(), 4);
  EXPECT_TRUE(core.onSensor(sample(4, 0), 0));
  EXPECT_TRUE(core.onSensor(sample(5, 0), 0)) << "the next trial starts with its sample 0";
  EXPECT_EQ(core.currentTrial(), 5);
  EXPECT_EQ(core.currentAttempt(), 1u);
  EXPECT_FALSE(core.onSensor(sample(4, 1), 0));
  EXPECT_EQ(core.lastDisposition(), Disposition::kIgnored);
  EXPECT_EQ(core.follower().count(protocol::Follow::kStale), 3u);
  EXPECT_TRUE(core.onSensor(sample(5, 1), 0)) << "trial 5 went on";
}

TEST_F(ControllerCoreTest, RejectsDuplicateOutOfOrderAndOutOfRangeIndices) {
  ControllerCore core(cfg_, kPlant);
  for (std::uint32_t t = 0; t < 3; ++t) ASSERT_TRUE(core.onSensor(sample(0, t), t));
  ilc::SensorSample duplicate = sample(0, 2);
  duplicate.stamp_ns(duplicate.stamp_ns() + 1);  // index 2 again, but not the sample answered
  EXPECT_FALSE(core.onSensor(duplicate, 3));
  expectRejected(core, "index");
  EXPECT_EQ(core.lastRejection().value, "2");
  EXPECT_FALSE(core.onSensor(sample(0, 1), 3));  // an earlier sample, even unchanged
  expectRejected(core, "index");
  EXPECT_FALSE(core.onSensor(sample(0, 0), 3));  // out of order
  expectRejected(core, "index");
  EXPECT_FALSE(core.onSensor(sample(0, n_ + 1), 3));  // no such sample
  expectRejected(core, "index");
  EXPECT_EQ(core.lastRejection().value, std::to_string(n_ + 1));
  EXPECT_EQ(core.nextIndex(), 3u);
  // After sample N the trial is over: nothing of it is accepted again.
  ASSERT_FALSE(core.onSensor(sample(0, n_), 4));
  ASSERT_EQ(core.lastDisposition(), Disposition::kUsed);
  EXPECT_FALSE(core.onSensor(sample(0, 5), 5));
  expectRejected(core, "index");
}

// A controller started while a trial runs (a restart) sees it first at a sample t > 0: its
// observer missed the start, so it answers nothing of that trial, and the next trial (or the
// repeat, from sample 0) as usual.
TEST_F(ControllerCoreTest, ATrialJoinedAfterItsSampleZeroIsNotAnswered) {
  ControllerCore core(cfg_, kPlant);
  ASSERT_EQ(core.onControl(control(1, ilc::TRIAL_RESET)), Disposition::kUsed);
  EXPECT_FALSE(core.onSensor(sample(1, 33), 1));
  expectRejected(core, "index");
  EXPECT_EQ(core.lastRejection().value, "33");
  EXPECT_EQ(core.lastRejection().why, "trial 1 was not followed from its sample 0: not answered");
  EXPECT_FALSE(core.onSensor(sample(1, 34), 2));
  expectRejected(core, "index");
  // The repeat of trial 1 (attempt 2), from its sample 0, is answered, with its attempt.
  const std::optional<ilc::ActuatorCommand> cmd = core.onSensor(ofAttempt(2, sample(1, 0)), 3);
  ASSERT_TRUE(cmd) << core.lastRejection().text();
  EXPECT_EQ(cmd->trial(), 1);
  EXPECT_EQ(cmd->attempt(), 2u);
  EXPECT_EQ(core.currentAttempt(), 2u);
  EXPECT_EQ(core.nextIndex(), 1u);
}

// A lockstep plant that got no command for sample t publishes it again (same stamp): the
// controller answers with the same command, without stepping the observer again.
TEST_F(ControllerCoreTest, TheSampleAnsweredLastComingAgainGetsTheSameCommand) {
  ControllerCore core(cfg_, kPlant);
  ControllerCore reference(cfg_, kPlant);
  ASSERT_EQ(core.onIlcInput(input(0, smoothInput())), Disposition::kUsed);
  ASSERT_EQ(reference.onIlcInput(input(0, smoothInput())), Disposition::kUsed);
  for (std::uint32_t t = 0; t < 6; ++t) {
    const std::optional<ilc::ActuatorCommand> first = core.onSensor(sample(0, t), 10 * t);
    ASSERT_TRUE(first);
    if (t == 2 || t == 4) {
      for (int again = 0; again < 2; ++again) {
        const std::optional<ilc::ActuatorCommand> repeat = core.onSensor(sample(0, t), 10 * t + 5);
        ASSERT_TRUE(repeat) << "t = " << t;
        EXPECT_EQ(core.lastDisposition(), Disposition::kUsed);
        EXPECT_EQ(repeat->index(), t);
        EXPECT_EQ(repeat->sensor_stamp_ns(), first->sensor_stamp_ns());
        EXPECT_EQ(repeat->u(), first->u());
        EXPECT_EQ(repeat->u_fb(), first->u_fb());
      }
    }
    // The observer was not stepped by the repeats: the same commands as without them.
    const std::optional<ilc::ActuatorCommand> want = reference.onSensor(sample(0, t), 10 * t);
    ASSERT_TRUE(want);
    EXPECT_EQ(first->u(), want->u()) << "t = " << t;
  }
  ASSERT_FALSE(core.onSensor(sample(0, n_), 100));
  const std::optional<TrialSummary> summary = core.takeFinishedTrial();
  ASSERT_TRUE(summary);
  EXPECT_EQ(summary->answered_again, 4u);
  EXPECT_EQ(summary->answered, 6u);
}

// ABORT or STOP of another attempt than the one followed stops nothing; of that attempt, its
// later samples are rejected and no stale command is sent.
TEST_F(ControllerCoreTest, RejectsSamplesOfAStoppedTrial) {
  ControllerCore core(cfg_, kPlant);
  ASSERT_TRUE(core.onSensor(sample(0, 0), 0));
  for (const ilc::TrialCommandKind kind : {ilc::TRIAL_ABORT, ilc::TRIAL_STOP}) {
    for (const std::uint32_t a : {0u, 2u})
      ASSERT_NE(core.onControl(control(0, kind, a)), Disposition::kRejected);
  }
  ASSERT_TRUE(core.onSensor(sample(0, 1), 1)) << "attempt 1 was not stopped";
  ASSERT_EQ(core.onControl(control(0, ilc::TRIAL_ABORT)), Disposition::kUsed);
  EXPECT_FALSE(core.onSensor(sample(0, 2), 2));
  expectRejected(core, "trial");
  EXPECT_EQ(core.lastRejection().why, "the trial was stopped");
  EXPECT_FALSE(core.staleCommand(1'000'000'000'000ull));
}

TEST_F(ControllerCoreTest, RejectsMalformedIlcInputsAndKeepsThePreviousOne) {
  ControllerCore core(cfg_, kPlant);
  const std::vector<double> good = smoothInput();
  ASSERT_EQ(core.onIlcInput(input(1, good)), Disposition::kUsed);
  EXPECT_EQ(core.readyTrial(), 1);

  EXPECT_EQ(core.onIlcInput(input(-1, good)), Disposition::kRejected);
  expectRejected(core, "iteration");

  ilc::IlcInput off_t = input(1, std::vector<double>(n_, 0.5));
  off_t.sample_time(cfg_.sample_time + 1e-9);
  EXPECT_EQ(core.onIlcInput(off_t), Disposition::kRejected);
  expectRejected(core, "sample_time");

  EXPECT_EQ(core.onIlcInput(input(1, std::vector<double>(n_ - 1, 0.5))), Disposition::kRejected);
  expectRejected(core, "u.size");
  EXPECT_EQ(core.lastRejection().value, std::to_string(n_ - 1));
  EXPECT_EQ(core.lastRejection().why, "expected N = " + std::to_string(n_));
  EXPECT_EQ(core.onIlcInput(input(1, std::vector<double>(n_ + 1, 0.5))), Disposition::kRejected);
  expectRejected(core, "u.size");

  std::vector<double> nan_u(n_, 0.5);
  nan_u[5] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(core.onIlcInput(input(1, nan_u)), Disposition::kRejected);
  expectRejected(core, "u[5]");

  std::vector<double> big_u(n_, 0.5);
  big_u[7] = -(cfg_.controller.u_max + 0.5);
  EXPECT_EQ(core.onIlcInput(input(2, big_u)), Disposition::kRejected);
  expectRejected(core, "u[7]");
  EXPECT_EQ(core.lastRejection().value, "-10.5");  // 17 digits: exactly -10.5
  EXPECT_EQ(core.lastRejection().why.rfind("exceeds controller.u_max = ", 0), 0u)
      << core.lastRejection().why;

  EXPECT_EQ(core.readyTrial(), 1) << "rejected inputs do not count";
  // Trial 1 runs with the input accepted first, not with any of the rejected ones.
  ASSERT_EQ(core.onControl(control(1, ilc::TRIAL_RESET)), Disposition::kUsed);
  for (std::uint32_t t = 0; t < 10; ++t) {
    const std::optional<ilc::ActuatorCommand> cmd = core.onSensor(sample(1, t), t);
    ASSERT_TRUE(cmd);
    EXPECT_EQ(cmd->u_ilc(), good[t]);
  }

  // A sample time within 1e-12 s of the configured one is the same sample time.
  ilc::IlcInput close_t = input(2, good);
  close_t.sample_time(cfg_.sample_time + 5e-13);
  EXPECT_EQ(core.onIlcInput(close_t), Disposition::kUsed);
  EXPECT_EQ(core.readyTrial(), 2);
}

// A restarted controller receives the trial-control history and the input history on two
// topics, in no fixed order: U(3) may come while it still knows only trial 1 (seen in the
// controller fault case: U(3) was then rejected as "beyond the next trial", and trial 3 was
// never ready again).
TEST_F(ControllerCoreTest, HoldsAnInputThatComesBeforeTheControlOfItsTrial) {
  ControllerCore core(cfg_, kPlant);
  ASSERT_EQ(core.onControl(control(1, ilc::TRIAL_RESET)), Disposition::kUsed);
  const std::vector<double> u3 = smoothInput();
  ASSERT_EQ(core.onIlcInput(input(2, std::vector<double>(n_, 0.25))), Disposition::kUsed);
  ASSERT_EQ(core.onIlcInput(input(3, u3)), Disposition::kUsed);
  // Held, but not reported as ready before its trial is the next one.
  EXPECT_EQ(core.readyTrial(), 2);
  ASSERT_EQ(core.onControl(control(2, ilc::TRIAL_RESET)), Disposition::kUsed);
  EXPECT_EQ(core.readyTrial(), 3);
  ASSERT_EQ(core.onControl(control(3, ilc::TRIAL_RESET)), Disposition::kUsed);
  for (std::uint32_t t = 0; t < 5; ++t) {
    const std::optional<ilc::ActuatorCommand> cmd = core.onSensor(sample(3, t), t);
    ASSERT_TRUE(cmd);
    EXPECT_EQ(cmd->u_ilc(), u3[t]);
  }
  // Far ahead is still refused, naming the iteration.
  const std::int32_t far = 3 + ControllerCore::kInputsAhead + 1;
  EXPECT_EQ(core.onIlcInput(input(far, u3)), Disposition::kRejected);
  expectRejected(core, "iteration");
  EXPECT_EQ(core.lastRejection().value, std::to_string(far));
  EXPECT_EQ(core.onIlcInput(input(far - 1, u3)), Disposition::kUsed);
  EXPECT_EQ(core.readyTrial(), 3);
}

// The fault seen in CI: a restarted controller gets the histories of trial_control (START
// trial 1, then RESET trial 3 attempt 2) and of ilc_input (U(1), U(2), U(3)) in any order.
// Whatever the order, afterwards it holds U(3) for trial 3: readyTrial() is 3, and sample 0
// of trial 3 attempt 2 is answered with U(3). Every interleaving of the two histories (each in
// its own order) is tried: inputs first, controls first, and the 8 mixed ones.
TEST_F(ControllerCoreTest, ARestartedControllerIsReadyForTrialThreeWhateverTheOrder) {
  std::vector<std::vector<double>> u(4);
  for (std::int32_t k = 1; k <= 3; ++k) {
    u[k] = smoothInput();
    for (double& v : u[k]) v *= 0.5 * k;
  }
  const ilc::TrialControl controls[] = {control(1, ilc::TRIAL_START, 1),
                                        control(3, ilc::TRIAL_RESET, 2)};
  int orders = 0;
  for (int first = 0; first < 5; ++first) {
    for (int second = first + 1; second < 5; ++second) {  // positions of the two controls
      ++orders;
      std::string order;
      ControllerCore core(cfg_, kPlant);
      int next_control = 0;
      std::int32_t next_input = 1;
      for (int pos = 0; pos < 5; ++pos) {
        if (pos == first || pos == second) {
          const ilc::TrialControl& c = controls[next_control++];
          order += "C" + std::to_string(c.trial()) + " ";
          EXPECT_EQ(core.onControl(c), Disposition::kUsed);
        } else {
          order += "U" + std::to_string(next_input) + " ";
          const Disposition d = core.onIlcInput(input(next_input, u[next_input]));
          // U(1) and U(2) are stale once trial 3 is known; U(3) is never refused.
          if (next_input == 3) {
            EXPECT_EQ(d, Disposition::kUsed) << order;
          }
          ++next_input;
        }
      }
      SCOPED_TRACE(order);
      EXPECT_EQ(core.readyTrial(), 3);
      EXPECT_EQ(core.currentTrial(), 3);
      EXPECT_EQ(core.currentAttempt(), 2u);
      EXPECT_EQ(core.onControl(control(3, ilc::TRIAL_START, 2)), Disposition::kUsed);
      const std::optional<ilc::ActuatorCommand> cmd = core.onSensor(ofAttempt(2, sample(3, 0)), 0);
      ASSERT_TRUE(cmd) << core.lastRejection().text();
      EXPECT_EQ(cmd->attempt(), 2u);
      EXPECT_EQ(cmd->u_ilc(), u[3][0]);
      EXPECT_FALSE(core.takeTrialWithoutInput());
    }
  }
  EXPECT_EQ(orders, 10);
}

// Before any trial control, every iteration is plausible (a late start gets the last 32
// inputs of a long experiment), but no more than kInputsAhead + 1 are kept: the newest.
TEST_F(ControllerCoreTest, HoldsABoundedNumberOfInputsBeforeAnyTrialControl) {
  ControllerCore core(cfg_, kPlant);
  const std::int32_t count = 3 * ControllerCore::kInputsAhead;
  for (std::int32_t k = 0; k < count; ++k)
    ASSERT_EQ(core.onIlcInput(input(k, std::vector<double>(n_, 0.001 * k))), Disposition::kUsed);
  EXPECT_EQ(core.readyTrial(), count - 1);
  ASSERT_EQ(core.onControl(control(count - 1, ilc::TRIAL_RESET)), Disposition::kUsed);
  const std::optional<ilc::ActuatorCommand> cmd = core.onSensor(sample(count - 1, 0), 0);
  ASSERT_TRUE(cmd);
  EXPECT_EQ(cmd->u_ilc(), 0.001 * (count - 1));
  // The oldest went first: trial count - 1 - kInputsAhead - 1 has no input any more.
  ControllerCore again(cfg_, kPlant);
  for (std::int32_t k = 0; k < count; ++k)
    ASSERT_EQ(again.onIlcInput(input(k, std::vector<double>(n_, 0.001 * k))), Disposition::kUsed);
  const std::int32_t dropped = count - ControllerCore::kInputsAhead - 2;
  ASSERT_EQ(again.onControl(control(dropped, ilc::TRIAL_RESET)), Disposition::kUsed);
  const std::optional<ilc::ActuatorCommand> zero = again.onSensor(sample(dropped, 0), 0);
  ASSERT_TRUE(zero);
  EXPECT_EQ(zero->u_ilc(), 0.0);
}

TEST_F(ControllerCoreTest, RejectsMalformedTrialControl) {
  ControllerCore core(cfg_, kPlant);
  ilc::TrialControl c = control(0, ilc::TRIAL_RESET);
  c.samples(n_ + 1);
  EXPECT_EQ(core.onControl(c), Disposition::kRejected);
  expectRejected(core, "samples");
  for (const ilc::TrialCommandKind kind : {ilc::TRIAL_RESET, ilc::TRIAL_START}) {
    EXPECT_EQ(core.onControl(control(0, kind, 0)), Disposition::kRejected);
    EXPECT_EQ(core.lastRejection().text(), "attempt = 0: attempts start at 1");
  }
  EXPECT_FALSE(core.follower().current()) << "no attempt followed";
  // Commands that are not of an attempt may carry 0.
  EXPECT_EQ(core.onControl(control(0, ilc::EXPERIMENT_DONE, 0)), Disposition::kUsed);
  EXPECT_TRUE(core.experimentDone());
}

// The identification trial (kIdentificationTrial = -1, with its own sample count) runs on the
// plant before the learning trials; its control and samples are not the controller's: ignored
// without a rejection, no command, and the learning state is untouched.
TEST_F(ControllerCoreTest, IgnoresTheIdentificationTrialQuietly) {
  ControllerCore core(cfg_, kPlant);
  ASSERT_EQ(core.onControl(control(0, ilc::TRIAL_RESET)), Disposition::kUsed);
  ilc::TrialControl c = control(kIdentificationTrial, ilc::TRIAL_RESET);
  c.samples(6250);
  EXPECT_EQ(core.onControl(c), Disposition::kIgnored);
  c.command(ilc::TRIAL_START);
  EXPECT_EQ(core.onControl(c), Disposition::kIgnored);
  for (const std::uint32_t t : {0u, 1u, 6000u}) {
    EXPECT_FALSE(core.onSensor(sample(kIdentificationTrial, t), t));
    EXPECT_EQ(core.lastDisposition(), Disposition::kIgnored);
  }
  EXPECT_EQ(core.ignoredCount(), 5u);
  EXPECT_EQ(core.currentTrial(), 0);
  EXPECT_TRUE(core.onSensor(sample(0, 0), 0)) << "trial 0 is still the one it is set up for";
}

// The stale timeout of paper.yaml is 0.1 s. After the last sample at time t0 the 0 V
// command for the next index comes once the stream has been silent for more than that, once
// per gap.
TEST_F(ControllerCoreTest, StaleStreamGivesOneZeroVoltCommandForTheNextIndex) {
  ControllerCore core(cfg_, kPlant);
  ASSERT_EQ(core.onIlcInput(input(0, smoothInput())), Disposition::kUsed);
  const std::uint64_t timeout = static_cast<std::uint64_t>(cfg_.controller.stale_timeout * 1e9);
  ASSERT_EQ(timeout, 100'000'000u);
  EXPECT_FALSE(core.staleDeadline()) << "no trial running yet";
  EXPECT_FALSE(core.staleCommand(10 * timeout));

  const std::uint64_t t0 = 50'000'000'000ull;
  for (std::uint32_t t = 0; t < 10; ++t) ASSERT_TRUE(core.onSensor(sample(0, t), t0));
  ASSERT_TRUE(core.staleDeadline());
  EXPECT_EQ(*core.staleDeadline(), t0 + timeout);
  EXPECT_FALSE(core.staleCommand(t0 + timeout));

  const std::optional<ilc::ActuatorCommand> stale = core.staleCommand(t0 + timeout + 1);
  ASSERT_TRUE(stale);
  EXPECT_EQ(stale->plant_id(), kPlant);
  EXPECT_EQ(stale->trial(), 0);
  EXPECT_EQ(stale->attempt(), 1u);
  EXPECT_EQ(stale->index(), 10u);
  EXPECT_EQ(stale->sensor_stamp_ns(), 0u);
  EXPECT_EQ(stale->u(), 0.0);
  EXPECT_EQ(stale->u_fb(), 0.0);
  EXPECT_EQ(stale->u_ilc(), 0.0);
  EXPECT_FALSE(core.staleCommand(t0 + 5 * timeout)) << "one command per gap";
  EXPECT_FALSE(core.staleDeadline());

  // The stream resumes: the sample is answered, and a later gap gives a new command.
  const std::uint64_t t1 = t0 + 6 * timeout;
  ASSERT_TRUE(core.onSensor(sample(0, 10), t1));
  EXPECT_FALSE(core.staleCommand(t1 + timeout / 2));
  const std::optional<ilc::ActuatorCommand> again = core.staleCommand(t1 + 2 * timeout);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->index(), 11u);

  // No command is due after sample N-1 is answered or once the trial ended.
  for (std::uint32_t t = 11; t < n_; ++t) ASSERT_TRUE(core.onSensor(sample(0, t), t1));
  EXPECT_FALSE(core.staleCommand(t1 + 10 * timeout));
  ASSERT_FALSE(core.onSensor(sample(0, n_), t1));
  EXPECT_FALSE(core.staleCommand(t1 + 10 * timeout));
}

TEST_F(ControllerCoreTest, StaleTimeoutZeroSwitchesTheStaleCommandOff) {
  ExperimentConfig cfg = cfg_;
  cfg.controller.stale_timeout = 0.0;
  ControllerCore core(cfg, kPlant);
  ASSERT_TRUE(core.onSensor(sample(0, 0), 0));
  EXPECT_FALSE(core.staleDeadline());
  EXPECT_FALSE(core.staleCommand(1'000'000'000'000ull));
}

// After 50 samples of trial 0 the observer state is far from zero; the first sample of
// trial 1 (with or without a RESET before it) must be answered as by a fresh LqgController.
TEST_F(ControllerCoreTest, ANewTrialResetsTheObserver) {
  for (const bool with_reset : {false, true}) {
    ControllerCore core(cfg_, kPlant);
    for (std::uint32_t t = 0; t < 50; ++t) ASSERT_TRUE(core.onSensor(sample(0, t), t));
    ASSERT_GT(core.lqg().stateEstimate().norm(), 1e-3);
    if (with_reset) {
      ASSERT_EQ(core.onControl(control(1, ilc::TRIAL_RESET)), Disposition::kUsed);
      EXPECT_EQ(core.lqg().stateEstimate().norm(), 0.0);
    }
    LqgController fresh = directLqg();
    for (std::uint32_t t = 0; t < 5; ++t) {
      const std::optional<ilc::ActuatorCommand> cmd = core.onSensor(sample(1, t), 100 + t);
      ASSERT_TRUE(cmd);
      EXPECT_EQ(cmd->trial(), 1);
      EXPECT_EQ(cmd->u_fb(), fresh.step(thetaM(t), ref_(t), 0.0).u_fb) << "t = " << t;
    }
  }
}

// A repeated trial (RESET of attempt 2 after attempt 1 was aborted) starts over from sample 0
// with a fresh observer and the same input.
TEST_F(ControllerCoreTest, ResetRepeatsTheSameTrial) {
  ControllerCore core(cfg_, kPlant);
  const std::vector<double> u = smoothInput();
  ASSERT_EQ(core.onIlcInput(input(0, u)), Disposition::kUsed);
  for (std::uint32_t t = 0; t < 30; ++t) ASSERT_TRUE(core.onSensor(sample(0, t), t));
  ASSERT_EQ(core.onControl(control(0, ilc::TRIAL_ABORT)), Disposition::kUsed);
  ASSERT_EQ(core.onControl(control(0, ilc::TRIAL_RESET, 2)), Disposition::kUsed);
  EXPECT_EQ(core.currentAttempt(), 2u);
  LqgController fresh = directLqg();
  for (std::uint32_t t = 0; t < 5; ++t) {
    const std::optional<ilc::ActuatorCommand> cmd =
        core.onSensor(ofAttempt(2, sample(0, t)), 100 + t);
    ASSERT_TRUE(cmd);
    EXPECT_EQ(cmd->attempt(), 2u);
    EXPECT_EQ(cmd->u_ilc(), u[t]);
    EXPECT_EQ(cmd->u_fb(), fresh.step(thetaM(t), ref_(t), u[t]).u_fb);
  }
}

// The RESET and START that preceded a run can be taken after the run's first samples (another
// topic): of the attempt followed, they change nothing (the observer is not reset mid-attempt).
// A copy of the old sample 0 is a duplicate; sample 0 of attempt 2, even with the very same
// stamp, begins the repeat with a fresh observer: the attempt number decides.
TEST_F(ControllerCoreTest, ALateResetOfTheAttemptFollowedChangesNothing) {
  ControllerCore core(cfg_, kPlant);
  const std::vector<double> u = smoothInput();
  ASSERT_EQ(core.onIlcInput(input(0, u)), Disposition::kUsed);
  LqgController direct = directLqg();
  for (std::uint32_t t = 0; t < 10; ++t) {
    ASSERT_TRUE(core.onSensor(sample(0, t), t));
    direct.step(thetaM(t), ref_(t), u[t]);
  }
  for (const ilc::TrialCommandKind kind : {ilc::TRIAL_RESET, ilc::TRIAL_START}) {
    EXPECT_EQ(core.onControl(control(0, kind)), Disposition::kUsed);
    EXPECT_EQ(core.nextIndex(), 10u);
  }
  // Current: samples 1 .. 9 (sample 0 began the attempt: newer) and the two controls.
  EXPECT_EQ(core.follower().count(protocol::Follow::kCurrent), 11u);
  const std::optional<ilc::ActuatorCommand> next = core.onSensor(sample(0, 10), 10);
  ASSERT_TRUE(next);
  EXPECT_EQ(next->u_fb(), direct.step(thetaM(10), ref_(10), u[10]).u_fb) << "observer kept";

  EXPECT_FALSE(core.onSensor(sample(0, 0), 11)) << "a copy of sample 0";
  expectRejected(core, "index");

  const std::optional<ilc::ActuatorCommand> first = core.onSensor(ofAttempt(2, sample(0, 0)), 12);
  ASSERT_TRUE(first);
  EXPECT_EQ(first->attempt(), 2u);
  EXPECT_EQ(first->u_fb(), directLqg().step(thetaM(0), ref_(0), u[0]).u_fb) << "fresh observer";
}

// Sample 0 of attempt 2 comes before the RESET and START of attempt 2 (control and samples are
// different topics), while attempt 1 runs, after it was aborted, or after it ended: the
// controller begins attempt 2 at that sample, and its late RESET and START change nothing.
// Every command equals, bit for bit, that of an undisturbed run that got RESET and START of
// attempt 2 first, and carries attempt 2; so does the TrialSummary.
TEST_F(ControllerCoreTest, ARepeatsSampleZeroBeforeItsResetBeginsTheRepeat) {
  const std::vector<double> u = smoothInput();
  std::vector<ilc::ActuatorCommand> want;
  {
    ControllerCore undisturbed(cfg_, kPlant);
    ASSERT_EQ(undisturbed.onIlcInput(input(0, u)), Disposition::kUsed);
    ASSERT_EQ(undisturbed.onControl(control(0, ilc::TRIAL_RESET, 2)), Disposition::kUsed);
    ASSERT_EQ(undisturbed.onControl(control(0, ilc::TRIAL_START, 2)), Disposition::kUsed);
    for (std::uint32_t t = 0; t < n_; ++t) {
      const std::optional<ilc::ActuatorCommand> cmd =
          undisturbed.onSensor(ofAttempt(2, sample(0, t)), 1000 + t);
      ASSERT_TRUE(cmd) << "t = " << t;
      want.push_back(*cmd);
    }
  }
  enum class Before { kRunning, kAborted, kEnded };
  for (const Before before : {Before::kRunning, Before::kAborted, Before::kEnded}) {
    SCOPED_TRACE(static_cast<int>(before));
    ControllerCore core(cfg_, kPlant);
    ASSERT_EQ(core.onIlcInput(input(0, u)), Disposition::kUsed);
    ASSERT_EQ(core.onControl(control(0, ilc::TRIAL_RESET, 1)), Disposition::kUsed);
    ASSERT_EQ(core.onControl(control(0, ilc::TRIAL_START, 1)), Disposition::kUsed);
    const std::uint32_t run = before == Before::kEnded ? n_ : 40;
    for (std::uint32_t t = 0; t < run; ++t) ASSERT_TRUE(core.onSensor(sample(0, t), t));
    if (before == Before::kAborted) {
      ASSERT_EQ(core.onControl(control(0, ilc::TRIAL_ABORT, 1)), Disposition::kUsed);
    }
    if (before == Before::kEnded) {
      ASSERT_FALSE(core.onSensor(sample(0, n_), n_));
      ASSERT_EQ(core.lastDisposition(), Disposition::kUsed);
      const std::optional<TrialSummary> first = core.takeFinishedTrial();
      ASSERT_TRUE(first);
      EXPECT_EQ(first->attempt, 1u);
    }
    ASSERT_GT(core.lqg().stateEstimate().norm(), 1e-3);

    for (std::uint32_t t = 0; t < n_; ++t) {
      if (t == 1) {
        EXPECT_EQ(core.onControl(control(0, ilc::TRIAL_RESET, 2)), Disposition::kUsed);
      }
      if (t == 3) {
        EXPECT_EQ(core.onControl(control(0, ilc::TRIAL_START, 2)), Disposition::kUsed);
      }
      const std::optional<ilc::ActuatorCommand> cmd =
          core.onSensor(ofAttempt(2, sample(0, t)), 1000 + t);
      ASSERT_TRUE(cmd) << "t = " << t << ": " << core.lastRejection().text();
      EXPECT_EQ(cmd->trial(), 0);
      EXPECT_EQ(cmd->attempt(), 2u);
      EXPECT_EQ(cmd->index(), t);
      EXPECT_EQ(cmd->sensor_stamp_ns(), want[t].sensor_stamp_ns());
      EXPECT_EQ(cmd->u_fb(), want[t].u_fb()) << "t = " << t;
      EXPECT_EQ(cmd->u_ilc(), want[t].u_ilc()) << "t = " << t;
      EXPECT_EQ(cmd->u(), want[t].u()) << "t = " << t;
    }
    EXPECT_EQ(core.currentAttempt(), 2u);
    ASSERT_FALSE(core.onSensor(ofAttempt(2, sample(0, n_)), 2000));
    takeCompleteTrial(core, 0, 2);
    // Attempt 1 is over for good: its samples are stale now.
    EXPECT_FALSE(core.onSensor(sample(0, run), 3000));
    EXPECT_EQ(core.lastDisposition(), Disposition::kIgnored);
  }
}

// A restarted controller gets the history (replayed) of earlier attempts after it follows a
// later one: their controls and samples are stale, ignored and counted, not rejected, and the
// attempt followed goes on as if they had not come.
TEST_F(ControllerCoreTest, ControlsAndSamplesOfAnEarlierAttemptAreStale) {
  ControllerCore core(cfg_, kPlant);
  ControllerCore reference(cfg_, kPlant);
  for (ControllerCore* c : {&core, &reference}) {
    ASSERT_EQ(c->onControl(control(2, ilc::TRIAL_RESET, 2)), Disposition::kUsed);
    for (std::uint32_t t = 0; t < 5; ++t) ASSERT_TRUE(c->onSensor(ofAttempt(2, sample(2, t)), t));
  }
  const std::uint64_t ignored = core.ignoredCount();
  const ilc::TrialControl history[] = {
      control(1, ilc::TRIAL_RESET, 1), control(1, ilc::TRIAL_START, 1),
      control(2, ilc::TRIAL_RESET, 1), control(2, ilc::TRIAL_START, 1),
      control(1, ilc::TRIAL_RESET, 3)};
  for (const ilc::TrialControl& c : history) {
    EXPECT_EQ(core.onControl(c), Disposition::kIgnored)
        << "trial " << c.trial() << " attempt " << c.attempt();
  }
  const ilc::SensorSample old_samples[] = {sample(2, 0), sample(2, 5), sample(1, 0),
                                           ofAttempt(3, sample(1, 7))};
  for (const ilc::SensorSample& s : old_samples) {
    EXPECT_FALSE(core.onSensor(s, 6));
    EXPECT_EQ(core.lastDisposition(), Disposition::kIgnored) << core.lastRejection().text();
  }
  EXPECT_EQ(core.follower().count(protocol::Follow::kStale), 9u);
  EXPECT_EQ(core.ignoredCount(), ignored + 9);
  EXPECT_EQ(core.currentTrial(), 2);
  EXPECT_EQ(core.currentAttempt(), 2u);
  EXPECT_EQ(core.nextIndex(), 5u);
  for (std::uint32_t t = 5; t < 10; ++t) {
    const std::optional<ilc::ActuatorCommand> cmd = core.onSensor(ofAttempt(2, sample(2, t)), t);
    const std::optional<ilc::ActuatorCommand> ref =
        reference.onSensor(ofAttempt(2, sample(2, t)), t);
    ASSERT_TRUE(cmd);
    ASSERT_TRUE(ref);
    EXPECT_EQ(cmd->u(), ref->u()) << "t = " << t;
    EXPECT_EQ(cmd->attempt(), 2u);
  }
}

// Attempt numbers may jump (the controller missed attempt 2, or the supervisor's repeat of
// it): attempt 3 is followed from its RESET, or from its sample 0 when that comes first, and
// attempt 2 is stale afterwards.
TEST_F(ControllerCoreTest, FollowsAnAttemptNumberThatJumps) {
  for (const bool by_reset : {true, false}) {
    SCOPED_TRACE(by_reset ? "by RESET" : "by sample 0");
    ControllerCore core(cfg_, kPlant);
    for (std::uint32_t t = 0; t < 20; ++t) ASSERT_TRUE(core.onSensor(sample(1, t), t));
    if (by_reset) {
      ASSERT_EQ(core.onControl(control(1, ilc::TRIAL_RESET, 3)), Disposition::kUsed);
      EXPECT_EQ(core.currentAttempt(), 3u);
      EXPECT_EQ(core.lqg().stateEstimate().norm(), 0.0);
    }
    const std::optional<ilc::ActuatorCommand> cmd = core.onSensor(ofAttempt(3, sample(1, 0)), 50);
    ASSERT_TRUE(cmd);
    EXPECT_EQ(cmd->attempt(), 3u);
    EXPECT_EQ(cmd->u_fb(), directLqg().step(thetaM(0), ref_(0), 0.0).u_fb);
    EXPECT_EQ(core.currentAttempt(), 3u);
    EXPECT_FALSE(core.onSensor(ofAttempt(2, sample(1, 0)), 51));
    EXPECT_EQ(core.lastDisposition(), Disposition::kIgnored);
    EXPECT_EQ(core.onControl(control(1, ilc::TRIAL_RESET, 2)), Disposition::kIgnored);
    EXPECT_EQ(core.nextIndex(), 1u);
  }
}

// A newer attempt seen first at a sample other than its sample 0 (its RESET and sample 0 not
// received: a controller restarted while it ran) is not answered: the observer has not seen its
// start. The attempt followed is unchanged, and the newer attempt is followed from its sample 0.
TEST_F(ControllerCoreTest, ANewerAttemptIsNotAnsweredFromASampleOtherThanZero) {
  ControllerCore core(cfg_, kPlant);
  for (std::uint32_t t = 0; t < 8; ++t) ASSERT_TRUE(core.onSensor(sample(0, t), t));
  EXPECT_FALSE(core.onSensor(ofAttempt(2, sample(0, 5)), 9));
  expectRejected(core, "index");
  EXPECT_EQ(core.lastRejection().value, "5");
  EXPECT_EQ(core.lastRejection().why,
            "trial 0 attempt 2 was not followed from its sample 0: not answered");
  EXPECT_FALSE(core.onSensor(sample(1, 3), 10));  // the next trial, not from its sample 0
  expectRejected(core, "index");
  EXPECT_EQ(core.lastRejection().why,
            "trial 1 attempt 1 was not followed from its sample 0: not answered");
  EXPECT_EQ(core.currentTrial(), 0);
  EXPECT_EQ(core.currentAttempt(), 1u);
  EXPECT_EQ(core.nextIndex(), 8u);
  // kNewer: the first sample (nothing followed yet) and the two refused.
  EXPECT_EQ(core.follower().count(protocol::Follow::kNewer), 3u);
  const std::optional<ilc::ActuatorCommand> cmd = core.onSensor(ofAttempt(2, sample(0, 0)), 11);
  ASSERT_TRUE(cmd);
  EXPECT_EQ(cmd->attempt(), 2u);
}

// Samples 5 and 6 lost on the way: the observer predicts through them with zero innovation
// (the direct run feeds theta_m = C xhat there), and sample 7 is answered.
TEST_F(ControllerCoreTest, LostSamplesAreBridgedByTheObserversPrediction) {
  ControllerCore core(cfg_, kPlant);
  const std::vector<double> u = smoothInput();
  ASSERT_EQ(core.onIlcInput(input(0, u)), Disposition::kUsed);
  LqgController direct = directLqg();
  for (std::uint32_t t = 0; t < 12; ++t) {
    if (t == 5 || t == 6) {
      direct.step(direct.design().C.dot(direct.stateEstimate()), ref_(t), u[t]);
      continue;
    }
    const std::optional<ilc::ActuatorCommand> cmd = core.onSensor(sample(0, t), t);
    ASSERT_TRUE(cmd);
    EXPECT_EQ(cmd->index(), t);
    EXPECT_EQ(cmd->u_fb(), direct.step(thetaM(t), ref_(t), u[t]).u_fb) << "t = " << t;
  }
  for (std::uint32_t t = 12; t < n_ - 3; ++t) ASSERT_TRUE(core.onSensor(sample(0, t), t));
  ASSERT_FALSE(core.onSensor(sample(0, n_), n_));  // n_-3 .. n_-1 lost too
  const std::optional<TrialSummary> summary = core.takeFinishedTrial();
  ASSERT_TRUE(summary);
  EXPECT_EQ(summary->lost, 5u);
  EXPECT_EQ(summary->answered, n_ - 5);
}

TEST_F(ControllerCoreTest, ATrialWithoutInputRunsWithZerosAndSaysSo) {
  ControllerCore core(cfg_, kPlant);
  ASSERT_EQ(core.onIlcInput(input(1, smoothInput())), Disposition::kUsed);
  EXPECT_EQ(core.readyTrial(), 1);
  const std::optional<ilc::ActuatorCommand> cmd = core.onSensor(sample(0, 0), 0);
  ASSERT_TRUE(cmd);
  EXPECT_EQ(cmd->u_ilc(), 0.0);
  EXPECT_EQ(core.takeTrialWithoutInput(), std::optional<std::int32_t>(0));
  EXPECT_FALSE(core.takeTrialWithoutInput()) << "once per trial";
  EXPECT_EQ(core.readyTrial(), 1);
}

// ready_trial is the highest iteration held; starting trial k forgets inputs below k only.
TEST_F(ControllerCoreTest, ReadyTrialIsTheHighestIterationHeld) {
  ControllerCore core(cfg_, kPlant);
  EXPECT_EQ(core.readyTrial(), -1);
  ASSERT_EQ(core.onIlcInput(input(0, smoothInput())), Disposition::kUsed);
  ASSERT_EQ(core.onIlcInput(input(2, std::vector<double>(n_, 1.0))), Disposition::kUsed);
  ASSERT_EQ(core.onIlcInput(input(1, std::vector<double>(n_, -1.0))), Disposition::kUsed);
  EXPECT_EQ(core.readyTrial(), 2);
  ASSERT_TRUE(core.onSensor(sample(0, 0), 0));
  ASSERT_TRUE(core.onSensor(sample(1, 0), 0));
  const std::optional<ilc::ActuatorCommand> cmd = core.onSensor(sample(1, 1), 0);
  ASSERT_TRUE(cmd);
  EXPECT_EQ(cmd->u_ilc(), -1.0);
  EXPECT_EQ(core.readyTrial(), 2);
}

// du_max = 0.5 V per sample and an ILC input that steps from 0 to 6 V at t = 10: the command
// follows u(t) = clamp(clamp(u_fb + u_ilc, +-u_max), u(t-1) +- du_max) with u(-1) = 0, where
// u_fb comes from a direct LQG run on the same samples (the rate limit does not touch the
// observer, as the u_max clamp does not). Same operations in the same order: EXPECT_EQ.
TEST_F(ControllerCoreTest, RateLimitBoundsTheChangeOfTheCommand) {
  cfg_.controller.du_max = 0.5;
  ControllerCore core(cfg_, kPlant);
  std::vector<double> u_ilc(n_, 0.0);
  for (std::uint32_t t = 10; t < n_; ++t) u_ilc[t] = 6.0;
  ASSERT_EQ(core.onIlcInput(input(0, u_ilc)), Disposition::kUsed);
  LqgController direct = directLqg();
  double previous = 0.0;
  std::uint32_t limited = 0;
  for (std::uint32_t t = 0; t < 40; ++t) {
    const std::optional<ilc::ActuatorCommand> cmd = core.onSensor(sample(0, t), t);
    ASSERT_TRUE(cmd) << "t = " << t;
    const LqgController::Step want = direct.step(thetaM(t), ref_(t), u_ilc[t]);
    EXPECT_EQ(cmd->u_fb(), want.u_fb) << "t = " << t;
    const double bounded =
        std::clamp(want.u_fb + u_ilc[t], -cfg_.controller.u_max, cfg_.controller.u_max);
    const double expected = std::clamp(bounded, previous - 0.5, previous + 0.5);
    EXPECT_EQ(cmd->u(), expected) << "t = " << t;
    EXPECT_LE(std::abs(cmd->u() - previous), 0.5 + 1e-12) << "t = " << t;
    if (expected != bounded) ++limited;
    previous = cmd->u();
  }
  // The 6 V step needs 12 samples of 0.5 V: at least 10 commands are rate-limited.
  EXPECT_GE(limited, 10u);
  ASSERT_FALSE(core.onSensor(sample(0, n_), 50));
  const std::optional<TrialSummary> summary = core.takeFinishedTrial();
  ASSERT_TRUE(summary);
  EXPECT_EQ(summary->rate_limited, limited);

  // A new trial starts from u(-1) = 0 again, not from the last command of the previous one.
  ASSERT_EQ(core.onIlcInput(input(1, std::vector<double>(n_, 6.0))), Disposition::kUsed);
  const std::optional<ilc::ActuatorCommand> first = core.onSensor(sample(1, 0), 60);
  ASSERT_TRUE(first);
  EXPECT_LE(std::abs(first->u()), 0.5);
}

TEST_F(ControllerCoreTest, RejectsSamplesWithAnyNonFiniteChannel) {
  ControllerCore core(cfg_, kPlant);
  ASSERT_TRUE(core.onSensor(sample(0, 0), 0));
  ilc::SensorSample acc = sample(0, 1);
  acc.arm_acc(std::numeric_limits<double>::infinity());
  EXPECT_FALSE(core.onSensor(acc, 1));
  expectRejected(core, "arm_acc");
  EXPECT_EQ(core.lastRejection().value, "inf");
  ilc::SensorSample enc = sample(0, 1);
  enc.theta_a_encoder(std::numeric_limits<double>::quiet_NaN());
  EXPECT_FALSE(core.onSensor(enc, 1));
  expectRejected(core, "theta_a_encoder");
  EXPECT_EQ(core.nextIndex(), 1u) << "a rejected sample does not advance the trial";
  EXPECT_TRUE(core.onSensor(sample(0, 1), 1));
}

// Trials only move forward: RESET or START of an earlier trial is stale: ignored (replayed
// history, or late), counted, and changes nothing; RESET of the attempt followed changes
// nothing either (it may be the one that preceded this run, taken late).
TEST_F(ControllerCoreTest, IgnoresControlForAnEarlierTrial) {
  ControllerCore core(cfg_, kPlant);
  ASSERT_EQ(core.onControl(control(3, ilc::TRIAL_RESET)), Disposition::kUsed);
  ASSERT_TRUE(core.onSensor(sample(3, 0), 0));
  ASSERT_TRUE(core.onSensor(sample(3, 1), 1));
  for (const ilc::TrialCommandKind kind : {ilc::TRIAL_RESET, ilc::TRIAL_START}) {
    EXPECT_EQ(core.onControl(control(2, kind)), Disposition::kIgnored);
  }
  EXPECT_EQ(core.follower().count(protocol::Follow::kStale), 2u);
  EXPECT_EQ(core.currentTrial(), 3);
  EXPECT_EQ(core.nextIndex(), 2u) << "the running trial went on untouched";
  EXPECT_TRUE(core.onSensor(sample(3, 2), 2));
  EXPECT_EQ(core.onControl(control(3, ilc::TRIAL_RESET)), Disposition::kUsed);
  EXPECT_EQ(core.nextIndex(), 3u);
  EXPECT_TRUE(core.onSensor(sample(3, 3), 3));
}

// Once trial k is known, an input for an earlier iteration is stale (history replayed after
// a restart: ignored and counted, not an error), one far beyond k is rejected. Before any
// trial, any iteration >= 0 is accepted (a late joiner).
TEST_F(ControllerCoreTest, IgnoresStaleAndRejectsFarFutureIlcInputs) {
  ControllerCore core(cfg_, kPlant);
  ASSERT_EQ(core.onIlcInput(input(7, smoothInput())), Disposition::kUsed);
  ASSERT_EQ(core.onControl(control(4, ilc::TRIAL_RESET)), Disposition::kUsed);
  EXPECT_EQ(core.staleInputs(), 0u);
  EXPECT_EQ(core.onIlcInput(input(3, smoothInput())), Disposition::kIgnored);
  EXPECT_EQ(core.staleInputs(), 1u);
  EXPECT_EQ(core.onIlcInput(input(1004, smoothInput())), Disposition::kRejected);
  expectRejected(core, "iteration");
  EXPECT_EQ(core.lastRejection().value, "1004");
  EXPECT_EQ(core.onIlcInput(input(4, smoothInput())), Disposition::kUsed);
  EXPECT_EQ(core.onIlcInput(input(5, smoothInput())), Disposition::kUsed);
}

}  // namespace
}  // namespace flexarm::controller
