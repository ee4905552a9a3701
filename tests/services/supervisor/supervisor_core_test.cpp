#include "supervisor/supervisor_core.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "flexarm_idl/names.hpp"

namespace flexarm::supervisor {
namespace {

constexpr int kN = 4;

SupervisorSettings settings(int iterations) {
  SupervisorSettings s;
  s.iterations = iterations;
  s.samples = kN;
  s.max_repeats = 2;
  s.ready_timeout = 5.0;
  s.trial_timeout = 5.0;
  s.record_timeout = 5.0;
  return s;
}

Eigen::VectorXd reference() { return Eigen::VectorXd::LinSpaced(kN + 1, 0.0, 1.0); }

// A status; a controller's or an estimator's says which attempt it follows (0 / 0: none).
ilc::ServiceStatus status(ilc::ServiceRole role, int ready, int followed_trial = 0,
                          std::uint32_t followed_attempt = 0) {
  ilc::ServiceStatus s;
  s.role(role);
  s.plant_id(0);
  s.ready_trial(ready);
  s.followed_trial(followed_trial);
  s.followed_attempt(followed_attempt);
  return s;
}

// The controller and the estimator took the RESET of attempt `attempt` of trial k: their
// statuses say they follow it and are ready for k.
void follow(SupervisorCore& c, int k, std::uint32_t attempt = 1, double now = -1.0) {
  c.onStatus(status(ilc::ROLE_CONTROLLER, k, k, attempt), now);
  c.onStatus(status(ilc::ROLE_ESTIMATOR, k, k, attempt), now);
}

// Every trial-scoped message carries its attempt (1: the first attempt at the trial).
ilc::TrialState state(int trial, ilc::TrialPhase phase, std::uint32_t attempt = 1) {
  ilc::TrialState s;
  s.plant_id(0);
  s.trial(trial);
  s.attempt(attempt);
  s.phase(phase);
  return s;
}

// A plant record whose arm encoder lags the reference by `lag` everywhere after t = 0, so
// max|e| = lag exactly.
ilc::PlantTrial plantTrial(int trial, double lag, bool completed = true,
                           std::uint32_t attempt = 1) {
  ilc::PlantTrial t;
  t.plant_id(0);
  t.trial(trial);
  t.attempt(attempt);
  t.outcome(completed ? ilc::TRIAL_COMPLETED : ilc::TRIAL_ABORTED);
  std::vector<double> enc(kN + 1);
  const Eigen::VectorXd r = reference();
  for (int i = 0; i <= kN; ++i) enc[i] = i == 0 ? 0.0 : r(i) - lag;
  t.theta_a_encoder(enc);
  t.theta_m(std::vector<double>(kN + 1, 0.5));
  t.arm_acc(std::vector<double>(kN + 1, 0.0));
  t.u(std::vector<double>(kN, 1.0));
  if (!completed) t.reason("no command for sample 2");
  return t;
}

ilc::EstimateTrial estimateTrial(int trial, std::uint32_t attempt = 1) {
  ilc::EstimateTrial t;
  t.plant_id(0);
  t.trial(trial);
  t.attempt(attempt);
  const Eigen::VectorXd r = reference();
  std::vector<double> v(r.data(), r.data() + kN + 1);
  t.theta_a_hat(v);
  return t;
}

// Whether step `a` sent the TrialControl `kind` for attempt `attempt` of trial `trial`.
::testing::AssertionResult sent(const SupervisorCore::Action& a, ilc::TrialCommandKind kind,
                                int trial, std::uint32_t attempt) {
  if (!a.control) return ::testing::AssertionFailure() << "no TrialControl sent";
  if (a.control->command() != kind || a.control->trial() != trial ||
      a.control->attempt() != attempt) {
    return ::testing::AssertionFailure()
           << "sent command " << static_cast<int>(a.control->command()) << " trial "
           << a.control->trial() << " attempt " << a.control->attempt() << ", expected command "
           << static_cast<int>(kind) << " trial " << trial << " attempt " << attempt;
  }
  return ::testing::AssertionSuccess();
}

void allUp(SupervisorCore& c, int ready) {
  for (auto r : {ilc::ROLE_PLANT, ilc::ROLE_CONTROLLER, ilc::ROLE_ESTIMATOR, ilc::ROLE_LEARNER,
                 ilc::ROLE_RECORDER})
    c.onStatus(status(r, ready));
}

// Drives attempt `attempt` of trial k from READY to its progress line (the RESET was sent).
void runTrial(SupervisorCore& c, int k, double lag, double& now, std::uint32_t attempt = 1) {
  follow(c, k, attempt);
  EXPECT_FALSE(c.onTrialState(state(k, ilc::PHASE_READY, attempt)));
  auto a = c.step(now += 0.1);
  ASSERT_TRUE(sent(a, ilc::TRIAL_START, k, attempt));
  EXPECT_EQ(a.control->samples(), static_cast<unsigned>(kN));
  EXPECT_FALSE(c.onPlantTrial(plantTrial(k, lag, true, attempt)));
  EXPECT_FALSE(c.onEstimateTrial(estimateTrial(k, attempt)));
  a = c.step(now += 0.1);
  ASSERT_TRUE(a.progress);
  EXPECT_EQ(a.progress->trial, k);
  EXPECT_EQ(a.progress->attempt, static_cast<int>(attempt));
  EXPECT_NEAR(a.progress->max_error_encoder, lag, 1e-15);
  EXPECT_DOUBLE_EQ(a.progress->max_error_estimate, 0.0);
}

TEST(SupervisorCore, SequencesTrialsAndFinishes) {
  SupervisorCore c(settings(2), reference());
  double now = 0.0;
  EXPECT_FALSE(c.step(now).control);  // nobody is up yet
  allUp(c, 0);
  auto a = c.step(now += 0.1);
  ASSERT_TRUE(sent(a, ilc::TRIAL_RESET, 0, 1));
  runTrial(c, 0, 0.2, now);
  // Trial 1 waits for the controller to hold U(1) and for the recorder to have stored trial
  // 0 (its status still says -1: allUp gave 0 to the others).
  c.onStatus(status(ilc::ROLE_RECORDER, -1));
  EXPECT_FALSE(c.step(now += 0.1).control);
  c.onStatus(status(ilc::ROLE_CONTROLLER, 1));
  c.onStatus(status(ilc::ROLE_ESTIMATOR, 1));
  EXPECT_FALSE(c.step(now += 0.1).control) << "started before the recorder stored trial 0";
  c.onStatus(status(ilc::ROLE_RECORDER, 0));
  a = c.step(now += 0.1);
  ASSERT_TRUE(sent(a, ilc::TRIAL_RESET, 1, 1));
  // Trial 0's records delivered again (a late duplicate) are stale: no rejection.
  EXPECT_FALSE(c.onEstimateTrial(estimateTrial(0)));
  EXPECT_EQ(c.staleCount(), 1u);
  runTrial(c, 1, 0.02, now);
  c.onStatus(status(ilc::ROLE_CONTROLLER, 2));
  c.onStatus(status(ilc::ROLE_ESTIMATOR, 2));
  c.onStatus(status(ilc::ROLE_RECORDER, 1));
  c.step(now += 0.1);
  runTrial(c, 2, 0.01, now);
  // The recorder confirms the last trial: done.
  EXPECT_FALSE(c.done());
  c.onStatus(status(ilc::ROLE_RECORDER, 2));
  a = c.step(now += 0.1);
  ASSERT_TRUE(a.control);
  EXPECT_EQ(a.control->command(), ilc::EXPERIMENT_DONE);
  EXPECT_TRUE(c.done());
  ASSERT_EQ(c.trials().size(), 3u);
  EXPECT_NEAR(c.trials()[1].ratio, 0.1, 1e-14);  // 0.02 / 0.2
  for (const TrialProgress& p : c.trials()) EXPECT_EQ(p.attempt, 1) << "trial " << p.trial;
  EXPECT_EQ(c.repeats(), 0);
  EXPECT_EQ(c.staleCount(), 1u);
}

// The learner's request for trial k + 1 (its IlcInput), as a law with adjoint trials sends it.
ilc::IlcInput request(int trial, ilc::TrialPurpose purpose, int iteration) {
  ilc::IlcInput in;
  in.plant_id(0);
  in.iteration(trial);
  in.sample_time(0.016);
  in.u(std::vector<double>(kN, 0.0));
  in.purpose(purpose);
  in.learning_iteration(iteration);
  return in;
}

// With adjoint trials (model_free) K = 2 learning iterations take trials 0 .. 4: learning
// trial 2i, its adjoint trial 2i + 1. Each trial starts with the purpose and the iteration the
// learner asked for, only once it has asked; a request out of sequence is not followed; the
// experiment ends after the learning trial of iteration K.
TEST(SupervisorCore, RunsTheAdjointTrialsTheLearnerAsksFor) {
  SupervisorSettings st = settings(2);
  st.adjoint_trials = true;
  SupervisorCore c(st, reference());
  EXPECT_EQ(c.lastTrial(), 4);
  double now = 0.0;
  allUp(c, 0);
  auto a = c.step(now += 0.1);
  ASSERT_TRUE(sent(a, ilc::TRIAL_RESET, 0, 1));
  EXPECT_EQ(a.control->purpose(), ilc::TRIAL_LEARNING);
  EXPECT_EQ(a.control->iteration(), 0);
  const ilc::TrialPurpose expect_purpose[] = {ilc::TRIAL_LEARNING, ilc::TRIAL_ADJOINT,
                                              ilc::TRIAL_LEARNING, ilc::TRIAL_ADJOINT,
                                              ilc::TRIAL_LEARNING};
  const int expect_iteration[] = {0, 0, 1, 1, 2};
  for (int k = 0; k <= 4; ++k) {
    runTrial(c, k, 0.2 / (k + 1), now);
    EXPECT_EQ(c.trials().back().purpose, expect_purpose[k]) << "trial " << k;
    EXPECT_EQ(c.trials().back().iteration, expect_iteration[k]) << "trial " << k;
    c.onStatus(status(ilc::ROLE_RECORDER, k));
    if (k == 4) break;
    c.onStatus(status(ilc::ROLE_CONTROLLER, k + 1));
    c.onStatus(status(ilc::ROLE_ESTIMATOR, k + 1));
    // The controller holds the input, but the learner has not said what trial k + 1 is for.
    EXPECT_FALSE(c.step(now += 0.1).control) << "trial " << k + 1 << " started without a request";
    if (k == 0) {
      // Out of sequence: the learning trial of iteration 2 right after learning trial 0.
      EXPECT_FALSE(c.onIlcInput(request(1, ilc::TRIAL_LEARNING, 1)));
      EXPECT_FALSE(c.onIlcInput(request(1, ilc::TRIAL_LEARNING, 1)));
      const auto w = c.step(now += 0.1);
      EXPECT_FALSE(w.control);
      ASSERT_EQ(w.log.size(), 1u);
      EXPECT_NE(w.log[0].find("out of sequence"), std::string::npos) << w.log[0];
    }
    EXPECT_FALSE(c.onIlcInput(request(k + 1, expect_purpose[k + 1], expect_iteration[k + 1])));
    a = c.step(now += 0.1);
    ASSERT_TRUE(sent(a, ilc::TRIAL_RESET, k + 1, 1));
    EXPECT_EQ(a.control->purpose(), expect_purpose[k + 1]);
    EXPECT_EQ(a.control->iteration(), expect_iteration[k + 1]);
  }
  a = c.step(now += 0.1);
  ASSERT_TRUE(a.control);
  EXPECT_EQ(a.control->command(), ilc::EXPERIMENT_DONE);
  EXPECT_TRUE(c.done());
  EXPECT_EQ(c.trials().size(), 5u);
}

// Requests that cannot be: an adjoint trial for a law without them, trial 0 as an adjoint
// trial, an iteration beyond the trial, a trial beyond the run, an unknown purpose.
TEST(SupervisorCore, RejectsRequestsThatCannotBe) {
  SupervisorCore plain(settings(2), reference());
  const auto r = plain.onIlcInput(request(1, ilc::TRIAL_ADJOINT, 0));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->field, "purpose");
  EXPECT_NE(r->why.find("model_free"), std::string::npos) << r->why;
  SupervisorSettings st = settings(2);
  st.adjoint_trials = true;
  SupervisorCore c(st, reference());
  auto bad = c.onIlcInput(request(0, ilc::TRIAL_ADJOINT, 0));
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->field, "purpose");
  bad = c.onIlcInput(request(3, ilc::TRIAL_ADJOINT, 3));
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->field, "learning_iteration");
  EXPECT_EQ(bad->value, "3");
  bad = c.onIlcInput(request(6, ilc::TRIAL_LEARNING, 3));
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->field, "iteration");
  bad = c.onIlcInput(request(1, static_cast<ilc::TrialPurpose>(7), 0));
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->field, "purpose");
  EXPECT_EQ(bad->value, "7");
  EXPECT_FALSE(c.onIlcInput(request(5, ilc::TRIAL_LEARNING, 3)));  // 0 .. 2K + 1
}

TEST(SupervisorCore, RepeatsAnAbortedTrialThenGivesUp) {
  SupervisorCore c(settings(1), reference());
  double now = 0.0;
  allUp(c, 0);
  c.step(now);
  for (std::uint32_t attempt = 1; attempt <= 3; ++attempt) {
    SCOPED_TRACE("attempt " + std::to_string(attempt));
    c.onTrialState(state(0, ilc::PHASE_READY, attempt));
    auto a = c.step(now += 0.1);
    // The plant aborted for want of commands: the controller may be gone, and its last
    // status (ready for 0, following the attempt before) proves nothing. START waits until
    // the controller and the estimator follow this attempt.
    EXPECT_FALSE(a.control) << "started without the controller and the estimator following";
    follow(c, 0, attempt);
    a = c.step(now += 0.1);
    ASSERT_TRUE(a.control);
    EXPECT_EQ(a.control->command(), ilc::TRIAL_START);
    EXPECT_EQ(a.control->attempt(), attempt);
    EXPECT_FALSE(c.onTrialState(state(0, ilc::PHASE_ABORTED, attempt)));
    EXPECT_FALSE(c.onPlantTrial(plantTrial(0, 0.1, false, attempt)));
    a = c.step(now += 0.1);
    ASSERT_FALSE(a.log.empty());
    if (attempt < 3) {
      // The repeat is the next attempt: RESET carries its number, and so does the log line.
      ASSERT_TRUE(sent(a, ilc::TRIAL_RESET, 0, attempt + 1));
      EXPECT_NE(a.log.front().find("no command for sample 2"), std::string::npos) << a.log.front();
      EXPECT_NE(a.log.front().find("(attempt " + std::to_string(attempt + 1) + ")"),
                std::string::npos)
          << a.log.front();
    }
  }
  EXPECT_TRUE(c.failed());
  EXPECT_NE(c.failure().find("trial 0"), std::string::npos) << c.failure();
  EXPECT_EQ(c.repeats(), 2);
  EXPECT_EQ(c.staleCount(), 0u);
}

// A recorder that is alive (its status keeps coming) but does not confirm trial 0 is waited
// for record_timeout, then the run goes on with one log line: it is slow, not gone (a silent
// one holds the run, see the liveliness tests).
TEST(SupervisorCore, ARecorderThatDoesNotConfirmIsWaitedForAtMostTheRecordTimeout) {
  SupervisorSettings st = settings(1);
  SupervisorCore c(st, reference());
  double now = 0.0;
  allUp(c, 0);
  c.onStatus(status(ilc::ROLE_RECORDER, -1));
  ASSERT_TRUE(sent(c.step(now += 0.1), ilc::TRIAL_RESET, 0, 1));
  runTrial(c, 0, 0.2, now);
  c.onStatus(status(ilc::ROLE_CONTROLLER, 1));
  c.onStatus(status(ilc::ROLE_ESTIMATOR, 1));
  SupervisorCore::Action a;
  while (now < st.record_timeout - 0.5) {
    c.onStatus(status(ilc::ROLE_RECORDER, -1), now);
    a = c.step(now += 0.5);
    ASSERT_FALSE(a.control) << "at " << now << " s";
  }
  for (int i = 0; i < 4 && !a.control; ++i) {
    c.onStatus(status(ilc::ROLE_RECORDER, -1), now);
    a = c.step(now += 0.5);
  }
  ASSERT_TRUE(sent(a, ilc::TRIAL_RESET, 1, 1));
  ASSERT_FALSE(a.log.empty());
  EXPECT_NE(a.log.front().find("recorder has not confirmed trial 0"), std::string::npos)
      << a.log.front();
  EXPECT_EQ(c.repeats(), 0);
}

// A controller restarted before START has lost nothing: no repeat, START waits until it
// holds the input again.
TEST(SupervisorCore, AControllerRestartedBeforeStartOnlyDelaysIt) {
  SupervisorCore c(settings(1), reference());
  double now = 0.0;
  allUp(c, 0);
  auto a = c.step(now);
  ASSERT_TRUE(a.control);
  EXPECT_EQ(a.control->command(), ilc::TRIAL_RESET);
  c.onStatus(status(ilc::ROLE_ESTIMATOR, 0, 0, 1));
  // Restarted: it took the RESET (from the control history) but holds no input yet.
  c.onStatus(status(ilc::ROLE_CONTROLLER, -1, 0, 1));
  c.onTrialState(state(0, ilc::PHASE_READY));
  a = c.step(now += 0.1);
  EXPECT_FALSE(a.control);
  EXPECT_EQ(c.repeats(), 0);
  c.onStatus(status(ilc::ROLE_CONTROLLER, 0, 0, 1));
  a = c.step(now += 0.1);
  ASSERT_TRUE(a.control);
  EXPECT_EQ(a.control->command(), ilc::TRIAL_START);
  EXPECT_EQ(c.repeats(), 0);
}

// The plant and the controller die together in trial 1. The controller's last status (it
// held U(1), it followed attempt 1) stays the newest one the supervisor has until the
// restarted controller sends its own: START of the repeat waits for a status that follows
// the repeat and holds U(1), and the RESET goes out again every reset_resend meanwhile (the
// restarted controller may have missed it).
TEST(SupervisorCore, TheLastStatusOfAControllerThatDiedDoesNotStartTheRepeat) {
  SupervisorCore c(settings(2), reference());
  double now = 0.0;
  allUp(c, 0);
  c.step(now);
  runTrial(c, 0, 0.2, now);
  c.onStatus(status(ilc::ROLE_CONTROLLER, 1, 0, 1));
  c.onStatus(status(ilc::ROLE_RECORDER, 0));
  ASSERT_TRUE(sent(c.step(now += 0.1), ilc::TRIAL_RESET, 1, 1));
  follow(c, 1, 1);
  c.onTrialState(state(1, ilc::PHASE_READY));
  ASSERT_TRUE(sent(c.step(now += 0.1), ilc::TRIAL_START, 1, 1));
  // Both die; the restarted plant reports ready_trial -1: trial 1 is repeated as attempt 2.
  c.onStatus(status(ilc::ROLE_PLANT, -1));
  ASSERT_TRUE(sent(c.step(now += 0.1), ilc::TRIAL_RESET, 1, 2));
  c.onTrialState(state(1, ilc::PHASE_READY, 2));
  c.onStatus(status(ilc::ROLE_ESTIMATOR, 1, 1, 2));
  // Plant READY, estimator following; the controller's status is still the dead one's.
  SupervisorCore::Action a = c.step(now += 0.1);
  EXPECT_FALSE(a.control) << "started on a dead controller's status";
  a = c.step(now += 1.0);
  ASSERT_TRUE(sent(a, ilc::TRIAL_RESET, 1, 2)) << "the RESET is sent again";
  // The restarted controller follows attempt 2 but has no input yet: still no START.
  c.onStatus(status(ilc::ROLE_CONTROLLER, 0, 1, 2));
  EXPECT_FALSE(c.step(now += 0.1).control);
  c.onStatus(status(ilc::ROLE_CONTROLLER, 1, 1, 2));
  ASSERT_TRUE(sent(c.step(now += 0.1), ilc::TRIAL_START, 1, 2));
  EXPECT_EQ(c.repeats(), 1);
}

TEST(SupervisorCore, RepeatsATrialTheLearnerRefused) {
  SupervisorCore c(settings(1), reference());
  double now = 0.0;
  allUp(c, 0);
  c.step(now);
  runTrial(c, 0, 0.2, now);
  // No U(1) within record_timeout: trial 0 is run again, as attempt 2.
  auto a = c.step(now += 6.0);
  ASSERT_TRUE(sent(a, ilc::TRIAL_RESET, 0, 2));
  EXPECT_EQ(c.repeats(), 1);
  EXPECT_TRUE(c.trials().empty());
  // Attempt 1's records, delivered again, are stale: they neither finish attempt 2 nor are
  // rejected.
  EXPECT_FALSE(c.onPlantTrial(plantTrial(0, 0.2)));
  EXPECT_FALSE(c.onEstimateTrial(estimateTrial(0)));
  EXPECT_EQ(c.staleCount(), 2u);
  runTrial(c, 0, 0.15, now, 2);
  ASSERT_EQ(c.trials().size(), 1u);
  EXPECT_EQ(c.trials()[0].attempt, 2);
}

TEST(SupervisorCore, StartDelayHoldsTrialZeroAfterTheServicesAreUp) {
  SupervisorSettings st = settings(1);
  st.start_delay = 2.0;
  SupervisorCore c(st, reference());
  c.step(0.0);
  allUp(c, 0);
  EXPECT_FALSE(c.step(1.0).control);  // up at t = 1: trial 0 at t = 3
  EXPECT_FALSE(c.step(2.9).control);
  const auto a = c.step(3.0);
  ASSERT_TRUE(a.control);
  EXPECT_EQ(a.control->command(), ilc::TRIAL_RESET);
  EXPECT_EQ(a.control->trial(), 0);

  st.start_delay = -1.0;
  EXPECT_THROW(SupervisorCore(st, reference()), std::invalid_argument);
  st.start_delay = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(SupervisorCore(st, reference()), std::invalid_argument);
}

// The wait for every service to be up is ready_timeout (flexarm-run lengthens it for a large
// lab, --ready-timeout): the supervisor gives up only past it, naming who is missing.
TEST(SupervisorCore, GivesUpOnServicesNotUpOnlyAfterTheReadyTimeout) {
  SupervisorSettings st = settings(1);
  st.ready_timeout = 64.0;
  SupervisorCore c(st, reference());
  c.step(0.0);
  EXPECT_FALSE(c.step(63.9).control);
  EXPECT_TRUE(c.failure().empty());
  c.step(64.1);
  EXPECT_EQ(c.failure().rfind("services not up after 64 s: ", 0), 0u) << c.failure();

  st.ready_timeout = 0.0;
  EXPECT_THROW(SupervisorCore(st, reference()), std::invalid_argument);
  st.ready_timeout = std::numeric_limits<double>::infinity();
  EXPECT_THROW(SupervisorCore(st, reference()), std::invalid_argument);
}

// A service whose status stops for liveliness_timeout is away: the supervisor holds (no
// timeout runs out) and goes on when it is back; a plant that comes back restarted (ready_trial
// went back) has lost the trial, which is repeated.
TEST(SupervisorCore, HoldsWhileAServiceIsAwayAndRepeatsTheTrialARestartedPlantLost) {
  SupervisorSettings st = settings(1);  // trial timeout 5 s, liveliness 3 s
  SupervisorCore c(st, reference());
  double now = 0.0;
  for (auto r : {ilc::ROLE_PLANT, ilc::ROLE_CONTROLLER, ilc::ROLE_ESTIMATOR, ilc::ROLE_LEARNER,
                 ilc::ROLE_RECORDER})
    c.onStatus(status(r, 0), now);
  auto a = c.step(now += 0.1);
  ASSERT_TRUE(a.control);
  EXPECT_EQ(a.control->command(), ilc::TRIAL_RESET);
  c.onTrialState(state(0, ilc::PHASE_READY));
  c.onStatus(status(ilc::ROLE_PLANT, 0), now);
  follow(c, 0, 1, now);
  a = c.step(now += 0.1);
  ASSERT_TRUE(a.control);
  EXPECT_EQ(a.control->command(), ilc::TRIAL_START);
  // Trial 0 runs; only the plant keeps reporting, for 20 s (far beyond the trial timeout).
  bool held = false;
  for (int i = 0; i < 200; ++i) {
    c.onStatus(status(ilc::ROLE_PLANT, 0), now += 0.1);
    a = c.step(now);
    EXPECT_FALSE(a.control) << "no repeat while the others are away";
    for (const auto& line : a.log) held = held || line.find("holding") != std::string::npos;
  }
  EXPECT_TRUE(held);
  EXPECT_EQ(c.repeats(), 0);
  // Everyone is back; then the plant reports ready_trial -1: it restarted.
  for (auto r : {ilc::ROLE_CONTROLLER, ilc::ROLE_ESTIMATOR, ilc::ROLE_LEARNER, ilc::ROLE_RECORDER})
    c.onStatus(status(r, 0), now);
  EXPECT_FALSE(c.step(now += 0.1).control);
  c.onStatus(status(ilc::ROLE_PLANT, -1), now);
  a = c.step(now += 0.1);
  ASSERT_TRUE(sent(a, ilc::TRIAL_RESET, 0, 2));
  EXPECT_EQ(c.repeats(), 1);
  // Without READY the RESET goes out again every second, for the same attempt.
  EXPECT_FALSE(c.step(now += 0.5).control);
  a = c.step(now += 0.6);
  ASSERT_TRUE(a.control);
  EXPECT_EQ(a.control->command(), ilc::TRIAL_RESET);
  EXPECT_EQ(a.control->attempt(), 2u);
  EXPECT_EQ(c.repeats(), 1) << "a resent RESET is not a repeat";
}

// Attempts are numbered per trial: 1 for the first, + 1 per repeat, 1 again at the next
// trial; every TrialControl of an attempt (RESET, a resent RESET, START) carries its number
// and TrialProgress.attempt is that wire attempt.
TEST(SupervisorCore, NumbersTheAttemptsOfEachTrial) {
  SupervisorCore c(settings(1), reference());
  double now = 0.0;
  allUp(c, 0);
  auto a = c.step(now += 0.1);
  ASSERT_TRUE(sent(a, ilc::TRIAL_RESET, 0, 1));
  // No READY for reset_resend (1 s): RESET again, still attempt 1 (no new attempt).
  a = c.step(now += 1.5);
  ASSERT_TRUE(a.control);
  EXPECT_EQ(a.control->command(), ilc::TRIAL_RESET);
  EXPECT_EQ(a.control->attempt(), 1u);
  c.onTrialState(state(0, ilc::PHASE_READY, 1));
  follow(c, 0, 1);
  a = c.step(now += 0.1);
  ASSERT_TRUE(a.control);
  EXPECT_EQ(a.control->command(), ilc::TRIAL_START);
  EXPECT_EQ(a.control->attempt(), 1u);
  // No record within trial_timeout (5 s): the first repeat, attempt 2.
  a = c.step(now += 6.0);
  ASSERT_TRUE(sent(a, ilc::TRIAL_RESET, 0, 2));
  runTrial(c, 0, 0.2, now, 2);
  ASSERT_EQ(c.trials().size(), 1u);
  EXPECT_EQ(c.trials()[0].attempt, 2);
  // The next trial starts again at attempt 1.
  c.onStatus(status(ilc::ROLE_CONTROLLER, 1));
  c.onStatus(status(ilc::ROLE_ESTIMATOR, 1));
  a = c.step(now += 0.1);
  ASSERT_TRUE(sent(a, ilc::TRIAL_RESET, 1, 1));
  runTrial(c, 1, 0.02, now, 1);
  ASSERT_EQ(c.trials().size(), 2u);
  EXPECT_EQ(c.trials()[1].attempt, 1);
  EXPECT_EQ(c.repeats(), 1);
  c.onStatus(status(ilc::ROLE_RECORDER, 1));
  a = c.step(now += 0.1);
  ASSERT_TRUE(a.control);
  EXPECT_EQ(a.control->command(), ilc::EXPERIMENT_DONE);
}

// The supervisor gives attempt 1 up (no record within trial_timeout) and resets the trial as
// attempt 2; the plant, still running attempt 1, aborts it on that RESET and its record
// arrives after attempt 2 has started. It is stale (not attempt 2's outcome): no repeat, no
// rejection, and attempt 2 ends with its own records.
TEST(SupervisorCore, ALateRecordOfTheAttemptItsResetAbortedIsStale) {
  SupervisorCore c(settings(1), reference());
  double now = 0.0;
  allUp(c, 0);
  c.step(now += 0.1);
  follow(c, 0, 1);
  c.onTrialState(state(0, ilc::PHASE_READY, 1));
  ASSERT_EQ(c.step(now += 0.1).control->command(), ilc::TRIAL_START);
  auto a = c.step(now += 6.0);
  ASSERT_TRUE(a.control);
  ASSERT_EQ(a.control->command(), ilc::TRIAL_RESET);
  ASSERT_EQ(a.control->attempt(), 2u);
  follow(c, 0, 2);
  c.onTrialState(state(0, ilc::PHASE_READY, 2));
  a = c.step(now += 0.1);
  ASSERT_TRUE(a.control);
  ASSERT_EQ(a.control->command(), ilc::TRIAL_START);
  ASSERT_EQ(a.control->attempt(), 2u);
  // The plant's reason text (plant_core) is data, not protocol: the attempt decides.
  ilc::PlantTrial aborted = plantTrial(0, 0.2, false, 1);
  aborted.reason("reset to trial 0 attempt 2 while running");
  EXPECT_FALSE(c.onTrialState(state(0, ilc::PHASE_ABORTED, 1)));
  EXPECT_FALSE(c.onPlantTrial(aborted)) << "stale, not a rejection";
  EXPECT_EQ(c.staleCount(), 2u);
  a = c.step(now += 0.1);
  EXPECT_FALSE(a.control) << "attempt 2 does not end with attempt 1's record";
  EXPECT_FALSE(a.progress);
  EXPECT_EQ(c.repeats(), 1);
  // Even a completed record of attempt 1 (arriving late) is not attempt 2's.
  EXPECT_FALSE(c.onPlantTrial(plantTrial(0, 0.3, true, 1)));
  EXPECT_FALSE(c.onEstimateTrial(estimateTrial(0, 1)));
  EXPECT_FALSE(c.step(now += 0.1).progress);
  EXPECT_EQ(c.staleCount(), 4u);
  EXPECT_FALSE(c.onPlantTrial(plantTrial(0, 0.2, true, 2)));
  EXPECT_FALSE(c.onEstimateTrial(estimateTrial(0, 2)));
  a = c.step(now += 0.1);
  ASSERT_TRUE(a.progress);
  EXPECT_EQ(a.progress->attempt, 2);
  EXPECT_NEAR(a.progress->max_error_encoder, 0.2, 1e-15);
  EXPECT_EQ(c.repeats(), 1);
  EXPECT_FALSE(c.failed());
}

// After a repeat, a READY the plant sent for the given-up attempt (late) is not READY for the
// new one: START of attempt 2 waits for READY of attempt 2.
TEST(SupervisorCore, ReadyOfAnEarlierAttemptDoesNotStartTheRepeat) {
  SupervisorCore c(settings(1), reference());
  double now = 0.0;
  allUp(c, 0);
  c.step(now += 0.1);
  follow(c, 0, 1);
  c.onTrialState(state(0, ilc::PHASE_READY, 1));
  ASSERT_EQ(c.step(now += 0.1).control->command(), ilc::TRIAL_START);
  auto a = c.step(now += 6.0);  // no record within trial_timeout: attempt 2
  ASSERT_TRUE(a.control);
  ASSERT_EQ(a.control->command(), ilc::TRIAL_RESET);
  ASSERT_EQ(a.control->attempt(), 2u);
  follow(c, 0, 2);
  EXPECT_FALSE(c.onTrialState(state(0, ilc::PHASE_READY, 1)));
  EXPECT_EQ(c.staleCount(), 1u);
  for (int i = 0; i < 5; ++i) {
    a = c.step(now += 0.1);
    EXPECT_FALSE(a.control) << "START on the READY of attempt 1";
  }
  EXPECT_FALSE(c.onTrialState(state(0, ilc::PHASE_READY, 2)));
  a = c.step(now += 0.1);
  ASSERT_TRUE(sent(a, ilc::TRIAL_START, 0, 2));
  EXPECT_EQ(c.repeats(), 1);
}

// Attempts are the supervisor's to number: a state or record of an attempt beyond the one under
// way (no plant runs it) is rejected, naming the trial and attempt, and changes nothing.
TEST(SupervisorCore, RejectsALaterAttemptThanTheOneUnderWay) {
  SupervisorCore c(settings(1), reference());
  double now = 0.0;
  allUp(c, 0);
  c.step(now += 0.1);
  std::optional<Rejection> r = c.onTrialState(state(0, ilc::PHASE_READY, 2));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->topic, "flexarm/trial_state");
  EXPECT_EQ(r->field, "attempt");
  EXPECT_EQ(r->value, "2");
  EXPECT_NE(r->why.find("ahead of the attempt under way, trial 0 attempt 1"), std::string::npos)
      << r->why;
  follow(c, 0, 1);
  EXPECT_FALSE(c.step(now += 0.1).control) << "a rejected READY is no READY";
  ASSERT_FALSE(c.onTrialState(state(0, ilc::PHASE_READY, 1)));
  auto a = c.step(now += 0.1);
  ASSERT_TRUE(a.control);
  ASSERT_EQ(a.control->command(), ilc::TRIAL_START);

  r = c.onPlantTrial(plantTrial(0, 0.3, true, 2));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->topic, "flexarm/plant_trial");
  EXPECT_EQ(r->field, "attempt");
  EXPECT_EQ(r->value, "2");
  r = c.onEstimateTrial(estimateTrial(0, 2));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->topic, "flexarm/estimate_trial");
  EXPECT_EQ(r->value, "2");
  // A later trial is ahead too, whatever its attempt.
  r = c.onPlantTrial(plantTrial(1, 0.3, true, 1));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->field, "trial");
  EXPECT_EQ(r->value, "1");
  EXPECT_FALSE(c.step(now += 0.1).progress) << "no record was taken";
  EXPECT_EQ(c.staleCount(), 0u) << "ahead is not stale";
  EXPECT_EQ(c.repeats(), 0);

  EXPECT_FALSE(c.onPlantTrial(plantTrial(0, 0.2, true, 1)));
  EXPECT_FALSE(c.onEstimateTrial(estimateTrial(0, 1)));
  a = c.step(now += 0.1);
  ASSERT_TRUE(a.progress);
  EXPECT_EQ(a.progress->attempt, 1);
  EXPECT_NEAR(a.progress->max_error_encoder, 0.2, 1e-15);
}

TEST(SupervisorCore, FailsWhenServicesNeverComeUp) {
  SupervisorCore c(settings(1), reference());
  c.onStatus(status(ilc::ROLE_PLANT, 0));
  c.step(0.0);
  c.step(6.0);
  EXPECT_TRUE(c.failed());
  EXPECT_NE(c.failure().find("controller"), std::string::npos) << c.failure();
  EXPECT_EQ(c.failure().find("plant"), std::string::npos) << c.failure();
}

TEST(SupervisorCore, IgnoresOtherPlants) {
  SupervisorCore c(settings(1), reference());
  ilc::ServiceStatus other = status(ilc::ROLE_CONTROLLER, 5);
  other.plant_id(7);
  EXPECT_FALSE(c.onStatus(other));
  allUp(c, 0);
  follow(c, 0, 1);
  double now = 0.0;
  c.step(now);
  c.onTrialState(state(0, ilc::PHASE_READY));
  ASSERT_EQ(c.step(now += 0.1).control->command(), ilc::TRIAL_START);
  // Another plant's records of this very trial and attempt are not this plant's.
  ilc::PlantTrial record = plantTrial(0, 0.1);
  record.plant_id(7);
  ilc::EstimateTrial estimate = estimateTrial(0);
  estimate.plant_id(7);
  EXPECT_FALSE(c.onPlantTrial(record));
  EXPECT_FALSE(c.onEstimateTrial(estimate));
  EXPECT_FALSE(c.step(now += 0.1).progress);
  EXPECT_EQ(c.staleCount(), 0u);
}

// The identification trial (kIdentificationTrial = -1, 6250 samples here against N = 4) ran
// on the plant before the supervisor started; its TrialState and PlantTrial come from the
// transient-local history. They are not the experiment's: dropped without a rejection, and
// neither READY nor a trial record is taken from them.
TEST(SupervisorCore, IgnoresTheIdentificationTrialQuietly) {
  SupervisorCore c(settings(1), reference());
  double now = 0.0;
  allUp(c, 0);
  c.onStatus(status(ilc::ROLE_PLANT, -1));  // the plant was last reset for trial -1
  auto a = c.step(now);
  ASSERT_TRUE(a.control);
  EXPECT_EQ(a.control->command(), ilc::TRIAL_RESET);
  ilc::TrialState done = state(-1, ilc::PHASE_READY);
  done.index(6250);
  EXPECT_FALSE(c.onTrialState(done));
  ilc::PlantTrial record = plantTrial(-1, 0.0);
  record.theta_m(std::vector<double>(6251, 0.0));
  EXPECT_FALSE(c.onPlantTrial(record));
  ilc::EstimateTrial estimate = estimateTrial(-1);
  EXPECT_FALSE(c.onEstimateTrial(estimate));
  EXPECT_FALSE(c.step(now += 0.1).control) << "READY of trial -1 is not READY of trial 0";
  runTrial(c, 0, 0.2, now);
}

// Malformed messages are dropped with what was wrong, and change nothing: the trial goes on
// with the real records and its progress line has the real numbers.
TEST(SupervisorCore, RejectsMalformedMessagesAndKeepsGoing) {
  SupervisorCore c(settings(1), reference());
  double now = 0.0;
  allUp(c, 0);
  follow(c, 0, 1);
  c.step(now);
  const double nan = std::numeric_limits<double>::quiet_NaN();

  ilc::ServiceStatus role = status(static_cast<ilc::ServiceRole>(12), 0);
  std::optional<Rejection> r = c.onStatus(role);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->topic, "flexarm/status");
  EXPECT_EQ(r->field, "role");
  EXPECT_EQ(r->value, "12");
  // ready_trial beyond K + 1 = 2: a controller cannot hold such an input.
  r = c.onStatus(status(ilc::ROLE_CONTROLLER, 1000000));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->field, "ready_trial");
  EXPECT_EQ(r->value, "1000000");
  EXPECT_TRUE(c.onStatus(status(ilc::ROLE_CONTROLLER, -7)));

  ilc::TrialState phase = state(0, static_cast<ilc::TrialPhase>(40));
  r = c.onTrialState(phase);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->field, "phase");
  r = c.onTrialState(state(1000, ilc::PHASE_READY));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->field, "trial");
  EXPECT_EQ(r->value, "1000");
  EXPECT_NE(r->why.find("ahead"), std::string::npos) << r->why;
  // Attempts start at 1 (protocol::checkTrialState); an IDLE state may carry 0.
  r = c.onTrialState(state(0, ilc::PHASE_READY, 0));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->topic, "flexarm/trial_state");
  EXPECT_EQ(r->field, "attempt");
  EXPECT_EQ(r->value, "0");
  EXPECT_EQ(r->why, "attempts start at 1");
  EXPECT_FALSE(c.step(now += 0.1).control) << "READY of attempt 0 is no READY";

  ASSERT_FALSE(c.onTrialState(state(0, ilc::PHASE_READY)));
  auto a = c.step(now += 0.1);
  ASSERT_TRUE(a.control);
  ASSERT_EQ(a.control->command(), ilc::TRIAL_START);
  // A READY of trial -1 after START (the identification trial's number: ignored without a
  // rejection) does not make the supervisor think the plant went back.
  EXPECT_FALSE(c.onTrialState(state(-1, ilc::PHASE_READY)));

  ilc::PlantTrial nan_record = plantTrial(0, 0.3);
  nan_record.theta_a_encoder()[2] = nan;
  r = c.onPlantTrial(nan_record);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->topic, "flexarm/plant_trial");
  EXPECT_EQ(r->field, "theta_a_encoder[2]");
  EXPECT_EQ(r->value, "nan");
  ilc::PlantTrial short_record = plantTrial(0, 0.3);
  short_record.theta_a_encoder().resize(2);
  r = c.onPlantTrial(short_record);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->field, "theta_a_encoder.size");
  ilc::PlantTrial short_u = plantTrial(0, 0.3);
  short_u.u().resize(kN - 1);
  r = c.onPlantTrial(short_u);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->field, "u.size");
  ilc::PlantTrial unknown = plantTrial(0, 0.3);
  unknown.outcome(static_cast<ilc::TrialOutcome>(5));
  r = c.onPlantTrial(unknown);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->field, "outcome");
  r = c.onPlantTrial(plantTrial(0, 0.3, true, 0));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->field, "attempt");
  EXPECT_EQ(r->why, "attempts start at 1");
  EXPECT_FALSE(c.step(now += 0.1).progress) << "no record was taken";
  EXPECT_FALSE(c.failed());
  EXPECT_EQ(c.repeats(), 0) << "an unknown outcome is not an abort";

  ilc::EstimateTrial oversized = estimateTrial(0);
  oversized.theta_a_hat().resize(ilc::kMaxTrialSamples, 0.0);
  r = c.onEstimateTrial(oversized);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->field, "theta_a_hat.size");
  ilc::EstimateTrial missing = estimateTrial(0);
  missing.missing({1, 1});
  r = c.onEstimateTrial(missing);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->field, "missing[1]");
  r = c.onEstimateTrial(estimateTrial(0, 0));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->topic, "flexarm/estimate_trial");
  EXPECT_EQ(r->field, "attempt");
  EXPECT_EQ(r->value, "0");
  EXPECT_EQ(c.staleCount(), 0u) << "a malformed message is not stale";

  EXPECT_FALSE(c.onPlantTrial(plantTrial(0, 0.2)));
  EXPECT_FALSE(c.onEstimateTrial(estimateTrial(0)));
  a = c.step(now += 0.1);
  ASSERT_TRUE(a.progress);
  EXPECT_NEAR(a.progress->max_error_encoder, 0.2, 1e-15);
}

TEST(SupervisorCore, RejectsReferenceOfWrongLength) {
  EXPECT_THROW(SupervisorCore(settings(1), Eigen::VectorXd::Zero(kN)), std::invalid_argument);
}

}  // namespace
}  // namespace flexarm::supervisor
