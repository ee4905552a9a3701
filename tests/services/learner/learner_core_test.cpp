// LearnerCore without DDS: the update it publishes, the order of records, every refusal and
// the per-plant state.
#include "learner/learner_core.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "config/experiment_design.hpp"

namespace flexarm::learner {
namespace {

// A short trial so the ILC design is quick: N = 1.6 / 0.016 = 100 samples, an S-curve to
// 0.5 rad (a = 0.5 / 0.5^2 = 2 rad/s^2), the report's model, LQG and ILC weights.
ExperimentConfig shortConfig() {
  ExperimentConfig cfg;
  cfg.sample_time = 0.016;
  cfg.reference.final_angle = 0.5;
  cfg.reference.rest_before = 0.2;
  cfg.reference.accel_time = 0.5;
  cfg.reference.duration = 1.6;
  return cfg;
}

// With the lifted matrices: the expected inputs come from LiftedIlc (eqs. 18-20), while the
// learner runs the configured default, the Riccati recursion (the same U(k+1) to ~1e-15).
const ExperimentDesign& design() {
  static const ExperimentDesign d = designExperiment(shortConfig(), DesignOptions{/*lifted=*/true});
  return d;
}

std::vector<double> toStd(const Eigen::VectorXd& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

// theta_a(0..N) of the nominal closed loop with input U: theta_a(0) = 0 (rest),
// theta_a(1..N) = Tr r(0..N-1) + Tu U (the lifted model the ILC is designed on).
Eigen::VectorXd simulatedArmAngle(const Eigen::VectorXd& U) {
  const ExperimentDesign& d = design();
  Eigen::VectorXd theta(d.N + 1);
  theta(0) = 0.0;
  theta.tail(d.N) = d.arm.Tr * d.ref_in + d.arm.Tu * U;
  return theta;
}

// The records of attempt `attempt` at `trial` (1: the first attempt).
ilc::PlantTrial plantTrial(std::uint32_t plant, std::int32_t trial, const Eigen::VectorXd& U,
                           std::uint32_t attempt = 1) {
  const int N = design().N;
  const Eigen::VectorXd theta = simulatedArmAngle(U);
  ilc::PlantTrial t;
  t.plant_id(plant);
  t.trial(trial);
  t.attempt(attempt);
  t.outcome(ilc::TRIAL_COMPLETED);
  t.start_ns(1000);
  t.end_ns(2000);
  t.theta_m(toStd(5.0 * theta));
  t.arm_acc(std::vector<double>(N + 1, 0.0));
  t.theta_a_encoder(toStd(theta));
  t.u(toStd(U));
  return t;
}

ilc::EstimateTrial estimateTrial(std::uint32_t plant, std::int32_t trial, const Eigen::VectorXd& U,
                                 std::uint32_t attempt = 1) {
  ilc::EstimateTrial e;
  e.plant_id(plant);
  e.trial(trial);
  e.attempt(attempt);
  e.estimator("encoder");
  e.theta_a_hat(toStd(simulatedArmAngle(U)));
  return e;
}

// U_{k+1} computed directly: Q (U_k + L (r(1..N) - theta_a(1..N))).
Eigen::VectorXd expectedNext(const Eigen::VectorXd& U) {
  const ExperimentDesign& d = design();
  const Eigen::VectorXd E = d.ref_out - simulatedArmAngle(U).tail(d.N);
  return d.ilc->update(U, E);
}

Eigen::VectorXd inputOf(const Outcome& out) {
  const std::vector<double>& u = out.input->u();
  return Eigen::Map<const Eigen::VectorXd>(u.data(), static_cast<Eigen::Index>(u.size()));
}

// Whether `out` is the update of U: Disposition::kUpdated, and its input within 1e-12
// (absolute; inputs are O(1) V) of LiftedIlc::update(U, E) applied directly, E from the
// simulated trial run with U.
::testing::AssertionResult isUpdateOf(const Outcome& out, const Eigen::VectorXd& U) {
  if (out.disposition != Disposition::kUpdated || !out.input) {
    return ::testing::AssertionFailure()
           << "not updated: " << toString(out.disposition) << " " << out.reason();
  }
  const double err = (inputOf(out) - expectedNext(U)).cwiseAbs().maxCoeff();
  if (!(err < 1e-12)) {
    return ::testing::AssertionFailure() << "max |u - update(U, E)| = " << err << " >= 1e-12";
  }
  return ::testing::AssertionSuccess();
}

// `out` is `d` for the message's field `field` with the value `value`.
void expectOutcome(const Outcome& out, Disposition d, const std::string& field,
                   const std::string& value) {
  EXPECT_EQ(out.disposition, d) << out.reason();
  EXPECT_EQ(out.field, field) << out.reason();
  EXPECT_EQ(out.value, value) << out.reason();
}

class LearnerCoreTest : public ::testing::Test {
 protected:
  LearnerCoreTest() : core(shortConfig()) {}
  int N() const { return design().N; }
  Eigen::VectorXd zeros() const { return Eigen::VectorXd::Zero(N()); }
  // What the core makes of plant 0's records of trial 0 (run with zeros) of `attempt`.
  Disposition plantRecord0(std::uint32_t attempt) {
    return core.onPlantTrial(plantTrial(0, 0, zeros(), attempt)).disposition;
  }
  Disposition estimateRecord0(std::uint32_t attempt) {
    return core.onEstimateTrial(estimateTrial(0, 0, zeros(), attempt)).disposition;
  }
  // Runs trial 0 (input zeros) through the core from the initial input: returns U_1.
  Eigen::VectorXd learnTrialZero() {
    core.initialInput(0);
    core.onPlantTrial(plantTrial(0, 0, zeros()));
    return inputOf(core.onEstimateTrial(estimateTrial(0, 0, zeros())));
  }
  LearnerCore core;
};

TEST_F(LearnerCoreTest, InitialInputIsIterationZeroWithZeros) {
  const ilc::IlcInput in = core.initialInput(3);
  EXPECT_EQ(in.plant_id(), 3u);
  EXPECT_EQ(in.iteration(), 0);
  EXPECT_DOUBLE_EQ(in.sample_time(), 0.016);
  ASSERT_EQ(in.u().size(), 100u);
  for (double v : in.u()) EXPECT_EQ(v, 0.0);
  EXPECT_EQ(core.iteration(3), 0);
  EXPECT_EQ(core.iteration(4), -1);
}

// Expected value: LiftedIlc::update applied directly to the same E_0 (the core must do
// exactly this computation); tolerance 1e-12 absolute (inputs are O(1) V).
TEST_F(LearnerCoreTest, UpdateAfterSimulatedTrialEqualsLiftedIlcUpdate) {
  core.initialInput(0);
  const Outcome first = core.onPlantTrial(plantTrial(0, 0, zeros()));
  EXPECT_EQ(first.disposition, Disposition::kHeld);
  EXPECT_FALSE(first.input);
  const Outcome out = core.onEstimateTrial(estimateTrial(0, 0, zeros()));
  ASSERT_EQ(out.disposition, Disposition::kUpdated) << out.reason();
  ASSERT_TRUE(out.input);
  EXPECT_EQ(out.input->plant_id(), 0u);
  EXPECT_EQ(out.input->iteration(), 1);
  EXPECT_DOUBLE_EQ(out.input->sample_time(), 0.016);
  const Eigen::VectorXd expected = expectedNext(zeros());
  ASSERT_EQ(out.input->u().size(), 100u);
  EXPECT_GT(expected.cwiseAbs().maxCoeff(), 1e-3);  // the update does move the input
  EXPECT_LT((inputOf(out) - expected).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GE(out.update_time.count(), 0);
  EXPECT_EQ(core.iteration(0), 1);
  EXPECT_LT((core.input(0) - expected).cwiseAbs().maxCoeff(), 1e-12);
}

TEST_F(LearnerCoreTest, RecordsInEitherOrderGiveTheSameInput) {
  LearnerCore other(shortConfig());
  core.initialInput(0);
  other.initialInput(0);
  ASSERT_EQ(core.onPlantTrial(plantTrial(0, 0, zeros())).disposition, Disposition::kHeld);
  const Outcome a = core.onEstimateTrial(estimateTrial(0, 0, zeros()));
  ASSERT_EQ(other.onEstimateTrial(estimateTrial(0, 0, zeros())).disposition, Disposition::kHeld);
  const Outcome b = other.onPlantTrial(plantTrial(0, 0, zeros()));
  ASSERT_EQ(a.disposition, Disposition::kUpdated);
  ASSERT_EQ(b.disposition, Disposition::kUpdated);
  EXPECT_EQ(a.input->u(), b.input->u());  // same arithmetic, bit for bit
}

// Two iterations: U_2 = update(U_1, E_1) with E_1 from the trial run with U_1 (1e-12).
TEST_F(LearnerCoreTest, SecondIterationUsesTheHeldInput) {
  const Eigen::VectorXd U1 = learnTrialZero();
  core.onEstimateTrial(estimateTrial(0, 1, U1));
  const Outcome out = core.onPlantTrial(plantTrial(0, 1, U1));
  ASSERT_TRUE(isUpdateOf(out, U1));
  EXPECT_EQ(out.input->iteration(), 2);
}

// A learner resumed at iteration 1 with U_1 (a restart) computes from trial 1's records the
// same U_2 as the learner that never stopped, bit for bit.
TEST_F(LearnerCoreTest, ResumedLearnerContinuesExactly) {
  const Eigen::VectorXd U1 = learnTrialZero();
  core.onEstimateTrial(estimateTrial(0, 1, U1));
  const Outcome undisturbed = core.onPlantTrial(plantTrial(0, 1, U1));
  ASSERT_EQ(undisturbed.disposition, Disposition::kUpdated);

  LearnerCore restarted(shortConfig());
  const ilc::IlcInput again = restarted.resume(0, 1, U1);
  EXPECT_EQ(again.iteration(), 1);
  EXPECT_EQ(again.u(), std::vector<double>(U1.data(), U1.data() + U1.size()));
  EXPECT_EQ(restarted.iteration(0), 1);
  // trial 0's records, delivered again by durability, are stale (history, not an error).
  EXPECT_EQ(restarted.onPlantTrial(plantTrial(0, 0, zeros())).disposition, Disposition::kStale);
  EXPECT_EQ(restarted.onEstimateTrial(estimateTrial(0, 0, zeros())).disposition,
            Disposition::kStale);
  restarted.onEstimateTrial(estimateTrial(0, 1, U1));
  const Outcome resumed = restarted.onPlantTrial(plantTrial(0, 1, U1));
  ASSERT_EQ(resumed.disposition, Disposition::kUpdated) << resumed.reason();
  EXPECT_EQ(resumed.input->u(), undisturbed.input->u());

  EXPECT_THROW(restarted.resume(0, -1, U1), std::invalid_argument);
  EXPECT_THROW(restarted.resume(0, 1, Eigen::VectorXd::Zero(N() - 1)), std::invalid_argument);
  Eigen::VectorXd bad = U1;
  bad(5) = std::nan("");
  EXPECT_THROW(restarted.resume(0, 1, bad), std::invalid_argument);
  bad(5) = 1e6;  // beyond controller.u_max
  EXPECT_THROW(restarted.resume(0, 1, bad), std::invalid_argument);
}

// A later trial is ignored ("future"); an earlier one is stale (a late duplicate or history):
// neither changes anything.
TEST_F(LearnerCoreTest, LaterTrialIsIgnoredEarlierTrialIsStale) {
  core.initialInput(0);
  const Outcome future = core.onPlantTrial(plantTrial(0, 1, zeros()));
  expectOutcome(future, Disposition::kIgnored, "trial", "1");
  EXPECT_NE(future.why.find("future"), std::string::npos) << future.why;
  EXPECT_FALSE(future.input);

  core.onPlantTrial(plantTrial(0, 0, zeros()));
  ASSERT_EQ(core.onEstimateTrial(estimateTrial(0, 0, zeros())).disposition, Disposition::kUpdated);
  const Eigen::VectorXd U1 = core.input(0);
  // A duplicate of trial 0 after the update is stale and changes nothing.
  const Outcome stale = core.onEstimateTrial(estimateTrial(0, 0, zeros()));
  EXPECT_EQ(stale.disposition, Disposition::kStale);
  EXPECT_STREQ(toString(stale.disposition), "stale");
  EXPECT_EQ(stale.field, "trial");
  EXPECT_EQ(stale.value, "0");
  EXPECT_NE(stale.why.find("an earlier trial: the current iteration is 1"), std::string::npos)
      << stale.why;
  EXPECT_FALSE(stale.input);
  EXPECT_EQ(core.onPlantTrial(plantTrial(0, 0, zeros())).disposition, Disposition::kStale);
  // A later attempt at trial 0 is stale too: trial 0 is over.
  EXPECT_EQ(plantRecord0(2), Disposition::kStale);
  EXPECT_EQ(core.iteration(0), 1);
  EXPECT_EQ(core.input(0), U1);
  // Trial 1's pair, with U_1, still updates.
  EXPECT_EQ(core.onPlantTrial(plantTrial(0, 1, U1)).disposition, Disposition::kHeld);
  EXPECT_EQ(core.onEstimateTrial(estimateTrial(0, 1, U1)).disposition, Disposition::kUpdated);
}

// The identification trial (kIdentificationTrial = -1) precedes the learning trials on the
// plant, and a learner that starts afterwards receives its PlantTrial from the transient-local
// history: not a learning trial, not an error, and the iteration-0 pair still updates.
TEST_F(LearnerCoreTest, IdentificationTrialIsNotLearnedFrom) {
  core.initialInput(0);
  ilc::PlantTrial identification = plantTrial(0, kIdentificationTrial, zeros());
  identification.theta_m(std::vector<double>(6251, 0.0));
  const Outcome out = core.onPlantTrial(identification);
  EXPECT_EQ(out.disposition, Disposition::kNotLearning);
  EXPECT_EQ(out.value, "-1");
  EXPECT_FALSE(out.input);
  EXPECT_STREQ(toString(out.disposition), "not a learning trial");
  EXPECT_EQ(core.iteration(0), 0);
  EXPECT_EQ(core.onPlantTrial(plantTrial(0, 0, zeros())).disposition, Disposition::kHeld);
  EXPECT_EQ(core.onEstimateTrial(estimateTrial(0, 0, zeros())).disposition, Disposition::kUpdated);
}

TEST_F(LearnerCoreTest, AbortedTrialIsRefused) {
  core.initialInput(0);
  ilc::PlantTrial t = plantTrial(0, 0, zeros());
  t.outcome(ilc::TRIAL_ABORTED);
  t.reason("command timeout at t = 17");
  const Outcome out = core.onPlantTrial(t);
  EXPECT_EQ(out.disposition, Disposition::kRefused);
  EXPECT_EQ(out.field, "outcome");
  EXPECT_NE(out.why.find("command timeout at t = 17"), std::string::npos) << out.why;
  EXPECT_FALSE(out.input);
  // Attempt 1 is refused: its estimate is stale, and attempt 2's estimate alone does not
  // complete a pair.
  const Outcome late = core.onEstimateTrial(estimateTrial(0, 0, zeros(), 1));
  expectOutcome(late, Disposition::kStale, "attempt", "1");
  EXPECT_EQ(estimateRecord0(2), Disposition::kHeld);
  EXPECT_EQ(core.iteration(0), 0);
}

TEST_F(LearnerCoreTest, WrongEstimateLengthIsRejectedNamingTheLength) {
  core.initialInput(0);
  core.onPlantTrial(plantTrial(0, 0, zeros()));
  ilc::EstimateTrial e = estimateTrial(0, 0, zeros());
  e.theta_a_hat().resize(60);
  const Outcome out = core.onEstimateTrial(e);
  expectOutcome(out, Disposition::kRejected, "theta_a_hat.size", "60");
  EXPECT_NE(out.why.find("101"), std::string::npos) << out.why;
  EXPECT_EQ(core.iteration(0), 0);
}

TEST_F(LearnerCoreTest, NonFiniteEstimateIsRejectedNamingTheIndex) {
  core.initialInput(0);
  ilc::EstimateTrial e = estimateTrial(0, 0, zeros());
  e.theta_a_hat()[17] = std::numeric_limits<double>::quiet_NaN();
  e.missing({17, 18});
  const Outcome out = core.onEstimateTrial(e);
  EXPECT_EQ(out.disposition, Disposition::kRejected);
  EXPECT_EQ(out.field, "theta_a_hat[17]");
  EXPECT_EQ(out.why, "not finite");
  EXPECT_EQ(out.missing, (std::vector<std::uint32_t>{17, 18}));
  EXPECT_EQ(out.reason(), "theta_a_hat[17] = nan: not finite");
}

TEST_F(LearnerCoreTest, BadPlantRecordIsRejectedNamingTheField) {
  core.initialInput(0);
  ilc::PlantTrial shortened = plantTrial(0, 0, zeros());
  shortened.u().resize(99);
  Outcome out = core.onPlantTrial(shortened);
  expectOutcome(out, Disposition::kRejected, "u.size", "99");

  ilc::PlantTrial infinite = plantTrial(0, 0, zeros());
  infinite.theta_m()[4] = std::numeric_limits<double>::infinity();
  out = core.onPlantTrial(infinite);
  expectOutcome(out, Disposition::kRejected, "theta_m[4]", "inf");
}

// Attempt 1 aborted: refused, its held estimate dropped, its records from then on stale (a
// duplicate cannot pair with the repeat's); attempt 2, the repeat, updates.
TEST_F(LearnerCoreTest, RefusalDropsThePairAndTheRepeatedTrialUpdates) {
  core.initialInput(0);
  ASSERT_EQ(estimateRecord0(1), Disposition::kHeld);
  ilc::PlantTrial aborted = plantTrial(0, 0, zeros(), 1);
  aborted.outcome(ilc::TRIAL_ABORTED);
  ASSERT_EQ(core.onPlantTrial(aborted).disposition, Disposition::kRefused);
  EXPECT_EQ(core.onPlantTrial(aborted).disposition, Disposition::kStale) << "no second refusal";
  EXPECT_EQ(estimateRecord0(1), Disposition::kStale);
  EXPECT_EQ(plantRecord0(1), Disposition::kStale);
  // Trial 0 again: the first record of the repeat is held, not paired with the refused one.
  EXPECT_EQ(estimateRecord0(2), Disposition::kHeld);
  const Outcome out = core.onPlantTrial(plantTrial(0, 0, zeros(), 2));
  ASSERT_TRUE(isUpdateOf(out, zeros()));
  EXPECT_EQ(out.input->iteration(), 1);
}

// Records pair only within one (trial, attempt). The plant's record of attempt 1 is held; the
// estimate of attempt 2 (the repeat) arrives: attempt 1's record is dropped, nothing is learnt
// until attempt 2's own plant record arrives, and then the update equals that of a clean
// attempt-2 pair (bit for bit, the same trial end). The same the other way round, where the
// dropped estimate (of a different measured trial) would change U_1 if it were used.
TEST_F(LearnerCoreTest, PairsRecordsOfTheSameAttemptOnly) {
  const Eigen::VectorXd other = Eigen::VectorXd::Constant(N(), 0.05);  // attempt 1's input
  ilc::PlantTrial plant1 = plantTrial(0, 0, other, 1);
  plant1.end_ns(1111);
  ilc::EstimateTrial estimate1 = estimateTrial(0, 0, other, 1);
  ilc::PlantTrial plant2 = plantTrial(0, 0, zeros(), 2);
  plant2.end_ns(2222);
  const ilc::EstimateTrial estimate2 = estimateTrial(0, 0, zeros(), 2);

  LearnerCore clean(shortConfig());
  clean.initialInput(0);
  ASSERT_EQ(clean.onPlantTrial(plant2).disposition, Disposition::kHeld);
  const Outcome want = clean.onEstimateTrial(estimate2);
  ASSERT_TRUE(isUpdateOf(want, zeros()));

  core.initialInput(0);
  ASSERT_EQ(core.onPlantTrial(plant1).disposition, Disposition::kHeld);
  const Outcome newer = core.onEstimateTrial(estimate2);
  EXPECT_EQ(newer.disposition, Disposition::kHeld) << "paired with attempt 1's record";
  EXPECT_FALSE(newer.input);
  EXPECT_EQ(core.iteration(0), 0);
  // Attempt 1 is older than the attempt held: its records are stale now.
  const Outcome older = core.onPlantTrial(plant1);
  expectOutcome(older, Disposition::kStale, "attempt", "1");
  EXPECT_EQ(core.onEstimateTrial(estimate1).disposition, Disposition::kStale);
  EXPECT_EQ(core.iteration(0), 0);
  const Outcome got = core.onPlantTrial(plant2);
  ASSERT_EQ(got.disposition, Disposition::kUpdated) << got.reason();
  EXPECT_EQ(got.input->iteration(), 1);
  EXPECT_EQ(got.input->u(), want.input->u());
  EXPECT_EQ(got.trial_end_ns, 2222u);

  // Estimate of attempt 1 held, then attempt 2's plant record and estimate.
  LearnerCore reversed(shortConfig());
  reversed.initialInput(0);
  ASSERT_EQ(reversed.onEstimateTrial(estimate1).disposition, Disposition::kHeld);
  EXPECT_EQ(reversed.onPlantTrial(plant2).disposition, Disposition::kHeld);
  EXPECT_EQ(reversed.onEstimateTrial(estimate1).disposition, Disposition::kStale);
  const Outcome rev = reversed.onEstimateTrial(estimate2);
  ASSERT_EQ(rev.disposition, Disposition::kUpdated) << rev.reason();
  EXPECT_EQ(rev.input->u(), want.input->u());
  EXPECT_EQ(rev.trial_end_ns, 2222u);
  // Had attempt 1's estimate been used, U_1 would differ (its measured trial is another).
  const Eigen::VectorXd from_attempt1 =
      design().ilc->update(zeros(), design().ref_out - simulatedArmAngle(other).tail(N()));
  EXPECT_GT((from_attempt1 - inputOf(want)).cwiseAbs().maxCoeff(), 1e-6);
}

// An attempt may jump (the learner missed the records of a repeat): attempt 3's record drops
// attempt 1's held one, and attempt 3's pair updates.
TEST_F(LearnerCoreTest, ANewerAttemptMayJumpOverMissedRepeats) {
  core.initialInput(0);
  ASSERT_EQ(estimateRecord0(1), Disposition::kHeld);
  EXPECT_EQ(plantRecord0(3), Disposition::kHeld);
  EXPECT_EQ(estimateRecord0(2), Disposition::kStale);
  const Outcome out = core.onEstimateTrial(estimateTrial(0, 0, zeros(), 3));
  ASSERT_TRUE(isUpdateOf(out, zeros()));
}

// A learner restarted from its persisted state (resume at iteration k = 3) receives the
// transient-local history of trials 0 .. 2, every attempt of them: each record is stale (not
// rejected, not ignored as future), nothing changes, and trial 3's pair then updates U_3.
TEST_F(LearnerCoreTest, ResumedLearnerTakesReplayedHistoryAsStale) {
  const Eigen::VectorXd U3 = Eigen::VectorXd::LinSpaced(N(), 0.0, 0.1);
  core.resume(0, 3, U3);
  for (std::int32_t trial = 0; trial < 3; ++trial) {
    for (std::uint32_t attempt = 1; attempt <= 2; ++attempt) {
      SCOPED_TRACE("trial " + std::to_string(trial) + " attempt " + std::to_string(attempt));
      const Outcome p = core.onPlantTrial(plantTrial(0, trial, zeros(), attempt));
      expectOutcome(p, Disposition::kStale, "trial", std::to_string(trial));
      EXPECT_NE(p.why.find("earlier trial"), std::string::npos) << p.why;
      const Outcome e = core.onEstimateTrial(estimateTrial(0, trial, zeros(), attempt));
      EXPECT_EQ(e.disposition, Disposition::kStale) << e.reason();
      EXPECT_FALSE(e.input);
      // An aborted record of those trials is history too: stale, not refused.
      ilc::PlantTrial aborted = plantTrial(0, trial, zeros(), attempt);
      aborted.outcome(ilc::TRIAL_ABORTED);
      EXPECT_EQ(core.onPlantTrial(aborted).disposition, Disposition::kStale);
    }
  }
  EXPECT_EQ(core.iteration(0), 3);
  EXPECT_EQ(core.input(0), U3);
  EXPECT_EQ(core.onEstimateTrial(estimateTrial(0, 3, U3)).disposition, Disposition::kHeld);
  const Outcome out = core.onPlantTrial(plantTrial(0, 3, U3));
  ASSERT_TRUE(isUpdateOf(out, U3));
  EXPECT_EQ(out.input->iteration(), 4);
}

// Attempts start at 1 (protocol::checkPlantTrial / checkEstimateTrial): a record of attempt 0
// is malformed, rejected with the field and value, and what is held stays.
TEST_F(LearnerCoreTest, AttemptZeroIsRejected) {
  core.initialInput(0);
  ASSERT_EQ(plantRecord0(1), Disposition::kHeld);
  const Outcome e = core.onEstimateTrial(estimateTrial(0, 0, zeros(), 0));
  expectOutcome(e, Disposition::kRejected, "attempt", "0");
  EXPECT_EQ(e.reason(), "attempt = 0: attempts start at 1");
  const Outcome p = core.onPlantTrial(plantTrial(0, 0, zeros(), 0));
  EXPECT_EQ(p.disposition, Disposition::kRejected);
  EXPECT_EQ(p.reason(), "attempt = 0: attempts start at 1");
  // Of a trial in the past or the future too: malformed before anything else.
  EXPECT_EQ(core.onPlantTrial(plantTrial(0, 5, zeros(), 0)).disposition, Disposition::kRejected);
  const Outcome out = core.onEstimateTrial(estimateTrial(0, 0, zeros(), 1));
  ASSERT_TRUE(isUpdateOf(out, zeros()));
  EXPECT_EQ(plantRecord0(0), Disposition::kRejected);
}

// A malformed record does not discard the good one held: a stranger's bad message cannot make
// the learner refuse a trial. The pair of good records then updates as usual.
TEST_F(LearnerCoreTest, MalformedRecordKeepsTheHeldRecords) {
  core.initialInput(0);
  ASSERT_EQ(core.onPlantTrial(plantTrial(0, 0, zeros())).disposition, Disposition::kHeld);
  ilc::PlantTrial bad_plant = plantTrial(0, 0, zeros());
  bad_plant.theta_a_encoder()[3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(core.onPlantTrial(bad_plant).disposition, Disposition::kRejected);
  ilc::EstimateTrial bad_estimate = estimateTrial(0, 0, zeros());
  bad_estimate.theta_a_hat().resize(ilc::kMaxTrialSamples);  // as long as the IDL allows
  const Outcome oversized = core.onEstimateTrial(bad_estimate);
  expectOutcome(oversized, Disposition::kRejected, "theta_a_hat.size",
                std::to_string(ilc::kMaxTrialSamples));
  const Outcome out = core.onEstimateTrial(estimateTrial(0, 0, zeros()));
  ASSERT_TRUE(isUpdateOf(out, zeros()));
}

TEST_F(LearnerCoreTest, UnknownOutcomeIsRejectedNotRefused) {
  core.initialInput(0);
  ASSERT_EQ(core.onEstimateTrial(estimateTrial(0, 0, zeros())).disposition, Disposition::kHeld);
  ilc::PlantTrial t = plantTrial(0, 0, zeros());
  t.outcome(static_cast<ilc::TrialOutcome>(7));
  const Outcome out = core.onPlantTrial(t);
  EXPECT_EQ(out.disposition, Disposition::kRejected);
  EXPECT_EQ(out.reason(), "outcome = 7: unknown outcome");
  EXPECT_EQ(core.onPlantTrial(plantTrial(0, 0, zeros())).disposition, Disposition::kUpdated);
}

// EstimateTrial.missing lists indices 0 .. N, each once, in increasing order.
TEST_F(LearnerCoreTest, MalformedMissingListIsRejected) {
  core.initialInput(0);
  const std::size_t n = static_cast<std::size_t>(N());
  struct Case {
    std::vector<std::uint32_t> missing;
    const char* field;
    std::string value;
  };
  const Case cases[] = {
      {std::vector<std::uint32_t>(n + 2, 0), "missing.size", std::to_string(n + 2)},
      {{3, static_cast<std::uint32_t>(n + 1)}, "missing[1]", std::to_string(n + 1)},
      {{5, 5}, "missing[1]", "5"},
      {{9, 4}, "missing[1]", "4"},
  };
  for (const Case& c : cases) {
    ilc::EstimateTrial e = estimateTrial(0, 0, zeros());
    e.missing(c.missing);
    const Outcome out = core.onEstimateTrial(e);
    EXPECT_EQ(out.disposition, Disposition::kRejected) << c.field;
    EXPECT_EQ(out.field, c.field);
    EXPECT_EQ(out.value, c.value);
  }
  ilc::EstimateTrial fine = estimateTrial(0, 0, zeros());
  fine.missing({0, 7, static_cast<std::uint32_t>(n)});
  EXPECT_EQ(core.onEstimateTrial(fine).disposition, Disposition::kHeld);
}

TEST(LearnerCoreLimits, InputBeyondUMaxIsRefused) {
  ExperimentConfig cfg = shortConfig();
  // max |U_1| for this trial is well above 1e-3 V (checked in the update test above).
  cfg.controller.u_max = 1e-3;
  LearnerCore core(cfg);
  core.initialInput(0);
  core.onPlantTrial(plantTrial(0, 0, Eigen::VectorXd::Zero(100)));
  const Outcome out = core.onEstimateTrial(estimateTrial(0, 0, Eigen::VectorXd::Zero(100)));
  EXPECT_EQ(out.disposition, Disposition::kRefused);
  EXPECT_EQ(out.field.rfind("u_next[", 0), 0u) << out.field;
  EXPECT_NE(out.why.find("controller.u_max"), std::string::npos) << out.why;
  // The node logs reason() with the refusal: the index, the value and the limit.
  EXPECT_EQ(out.reason(), out.field + " = " + out.value + ": |u| exceeds controller.u_max = 0.001");
  EXPECT_GT(std::abs(std::stod(out.value)), 1e-3) << out.value;
  EXPECT_FALSE(out.input);
  EXPECT_EQ(core.iteration(0), 0);
  EXPECT_EQ(core.input(0), Eigen::VectorXd::Zero(100));

  // The refused attempt 1 is used up: its records, delivered again, are stale (not refused
  // again, not paired with attempt 2's).
  const Eigen::VectorXd zeros = Eigen::VectorXd::Zero(100);
  EXPECT_EQ(core.onPlantTrial(plantTrial(0, 0, zeros, 1)).disposition, Disposition::kStale);
  EXPECT_EQ(core.onEstimateTrial(estimateTrial(0, 0, zeros, 1)).disposition, Disposition::kStale);
  // Attempt 2 measures an error s E_0 with s small enough that U_1 = s Q L E_0 (U_0 = 0, the
  // update is linear) stays within u_max: s = 0.5e-3 / max|U_1 of attempt 1|.
  const ExperimentDesign& d = design();
  const Eigen::VectorXd E0 = d.ref_out - simulatedArmAngle(zeros).tail(d.N);
  const double s = 0.5e-3 / d.ilc->update(zeros, E0).cwiseAbs().maxCoeff();
  ilc::EstimateTrial small = estimateTrial(0, 0, zeros, 2);
  Eigen::VectorXd hat(d.N + 1);
  hat(0) = 0.0;
  hat.tail(d.N) = d.ref_out - s * E0;
  small.theta_a_hat(toStd(hat));
  EXPECT_EQ(core.onEstimateTrial(small).disposition, Disposition::kHeld);
  const Outcome repeat = core.onPlantTrial(plantTrial(0, 0, zeros, 2));
  ASSERT_EQ(repeat.disposition, Disposition::kUpdated) << repeat.reason();
  // Reference: LiftedIlc's update of the same E (1e-12 absolute, |u| <= 0.5e-3 V).
  const Eigen::VectorXd want = d.ilc->update(zeros, d.ref_out - hat.tail(d.N));
  EXPECT_NEAR(want.cwiseAbs().maxCoeff(), 0.5e-3, 1e-12);
  EXPECT_LT((inputOf(repeat) - want).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(core.iteration(0), 1);
}

TEST_F(LearnerCoreTest, UnservedPlantIsReportedAsOtherPlant) {
  core.initialInput(0);
  const Outcome out = core.onPlantTrial(plantTrial(7, 0, zeros()));
  expectOutcome(out, Disposition::kOtherPlant, "plant_id", "7");
}

TEST_F(LearnerCoreTest, PlantsKeepSeparateState) {
  core.initialInput(0);
  core.initialInput(1);
  // Plant 0 completes trial 0; plant 1 holds only its estimate.
  core.onPlantTrial(plantTrial(0, 0, zeros()));
  EXPECT_EQ(core.onEstimateTrial(estimateTrial(1, 0, zeros())).disposition, Disposition::kHeld);
  const Outcome p0 = core.onEstimateTrial(estimateTrial(0, 0, zeros()));
  ASSERT_EQ(p0.disposition, Disposition::kUpdated);
  EXPECT_EQ(p0.input->plant_id(), 0u);
  EXPECT_EQ(core.iteration(0), 1);
  EXPECT_EQ(core.iteration(1), 0);
  EXPECT_EQ(core.input(1), Eigen::VectorXd::Zero(100));
  // Plant 1's trial 1 is in the future for it; its trial 0 completes with its own U_0.
  EXPECT_EQ(core.onPlantTrial(plantTrial(1, 1, zeros())).disposition, Disposition::kIgnored);
  const Outcome p1 = core.onPlantTrial(plantTrial(1, 0, zeros()));
  ASSERT_EQ(p1.disposition, Disposition::kUpdated);
  EXPECT_EQ(p1.input->plant_id(), 1u);
  EXPECT_EQ(p1.input->iteration(), 1);
  EXPECT_EQ(p1.input->u(), p0.input->u());  // same records, same arithmetic
}

// One learner serves 32 plants at once, each with its own iteration and input: plant P runs
// its trials with a different input, so every plant's U_{k+1} is its own; each equals
// LiftedIlc's update (1e-12 absolute) and reports its trial's end time.
TEST_F(LearnerCoreTest, ThirtyTwoPlantsAreServedAtOnce) {
  constexpr std::uint32_t kPlants = 32;
  for (std::uint32_t p = 0; p < kPlants; ++p) core.initialInput(p);
  ASSERT_EQ(core.plants().size(), kPlants);
  EXPECT_EQ(core.plants().front(), 0u);
  EXPECT_EQ(core.plants().back(), kPlants - 1);
  for (int k = 0; k < 2; ++k) {
    for (std::uint32_t p = 0; p < kPlants; ++p) {
      SCOPED_TRACE("plant " + std::to_string(p) + ", trial " + std::to_string(k));
      const Eigen::VectorXd U = core.input(p);
      ilc::PlantTrial t = plantTrial(p, k, U);
      t.end_ns(1000000u + p);
      // Plants differ: plant p's measured trial is its own (the estimate scaled by 1 + p/100).
      ilc::EstimateTrial e = estimateTrial(p, k, U);
      std::vector<double> hat = e.theta_a_hat();
      for (double& v : hat) v *= 1.0 + p / 100.0;
      e.theta_a_hat(hat);
      EXPECT_EQ(core.onEstimateTrial(e).disposition, Disposition::kHeld);
      const Outcome out = core.onPlantTrial(t);
      ASSERT_EQ(out.disposition, Disposition::kUpdated) << out.reason();
      EXPECT_EQ(out.input->plant_id(), p);
      EXPECT_EQ(out.input->iteration(), k + 1);
      EXPECT_EQ(out.trial_end_ns, 1000000u + p);
      const Eigen::Map<const Eigen::VectorXd> hat_out(hat.data() + 1, N());
      const Eigen::VectorXd want = design().ilc->update(U, design().ref_out - hat_out);
      EXPECT_LT((inputOf(out) - want).cwiseAbs().maxCoeff(), 1e-12);
    }
  }
  for (std::uint32_t p = 0; p < kPlants; ++p) EXPECT_EQ(core.iteration(p), 2);
  EXPECT_NE(core.input(0), core.input(31));
}

// ilc.solver: lifted runs LiftedIlc in the learner; the same inputs as the default (riccati)
// to 1e-12 absolute.
TEST(LearnerCoreSolver, LiftedAndRiccatiLearnersPublishTheSameInput) {
  ExperimentConfig cfg = shortConfig();
  LearnerCore riccati(cfg);
  cfg.ilc.solver = IlcSolver::kLifted;
  LearnerCore lifted(cfg);
  const Eigen::VectorXd zeros = Eigen::VectorXd::Zero(riccati.samples());
  Outcome a, b;
  for (LearnerCore* core : {&riccati, &lifted}) {
    core->initialInput(0);
    core->onPlantTrial(plantTrial(0, 0, zeros));
    (core == &riccati ? a : b) = core->onEstimateTrial(estimateTrial(0, 0, zeros));
  }
  ASSERT_EQ(a.disposition, Disposition::kUpdated);
  ASSERT_EQ(b.disposition, Disposition::kUpdated);
  EXPECT_GT(inputOf(a).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_LT((inputOf(a) - inputOf(b)).cwiseAbs().maxCoeff(), 1e-12);
}

// A lab of rigs designed on their own models: plant 1 gets a design of its own (a stiffer
// model, another u_max) and learns with it, plant 0 keeps the constructor's. Each plant's
// U(1) equals, to 1e-12 (absolute, inputs are O(1) V), that of a learner built on that
// plant's config alone and fed the same records.
TEST(LearnerCoreDesigns, APlantWithADesignOfItsOwnLearnsWithIt) {
  ExperimentConfig stiff = shortConfig();
  stiff.model.k *= 1.1;
  stiff.model.Ja *= 0.95;
  stiff.controller.u_max = 9.0;
  LearnerCore lab(shortConfig());
  lab.addDesign(1, stiff);
  EXPECT_FALSE(lab.hasOwnDesign(0));
  EXPECT_TRUE(lab.hasOwnDesign(1));
  EXPECT_EQ(lab.inputLimit(1), 9.0);
  EXPECT_EQ(lab.inputLimit(0), shortConfig().controller.u_max);
  LearnerCore alone_nominal(shortConfig());
  LearnerCore alone_stiff(stiff);
  const Eigen::VectorXd zeros = Eigen::VectorXd::Zero(design().N);
  for (std::uint32_t p : {0u, 1u}) {
    (void)lab.initialInput(p);
    (void)lab.onPlantTrial(plantTrial(p, 0, zeros));
  }
  (void)alone_nominal.initialInput(0);
  (void)alone_stiff.initialInput(1);
  (void)alone_nominal.onPlantTrial(plantTrial(0, 0, zeros));
  (void)alone_stiff.onPlantTrial(plantTrial(1, 0, zeros));
  const Outcome lab0 = lab.onEstimateTrial(estimateTrial(0, 0, zeros));
  const Outcome lab1 = lab.onEstimateTrial(estimateTrial(1, 0, zeros));
  const Outcome want0 = alone_nominal.onEstimateTrial(estimateTrial(0, 0, zeros));
  const Outcome want1 = alone_stiff.onEstimateTrial(estimateTrial(1, 0, zeros));
  for (const Outcome* o : {&lab0, &lab1, &want0, &want1})
    ASSERT_EQ(o->disposition, Disposition::kUpdated) << o->reason();
  EXPECT_LT((inputOf(lab0) - inputOf(want0)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((inputOf(lab1) - inputOf(want1)).cwiseAbs().maxCoeff(), 1e-12);
  // The two designs differ: the plants' inputs are not the same.
  EXPECT_GT((inputOf(lab0) - inputOf(lab1)).cwiseAbs().maxCoeff(), 1e-6);
}

// Every plant of one learner has N samples of period T: a design of another N or T is
// refused, naming the plant and both values.
TEST(LearnerCoreDesigns, ADesignOfAnotherTrialLengthIsRefusedNamingThePlant) {
  LearnerCore lab(shortConfig());
  ExperimentConfig longer = shortConfig();
  longer.reference.duration = 3.2;
  try {
    lab.addDesign(7, longer);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("plant 7"), std::string::npos) << what;
    EXPECT_NE(what.find("N = 200"), std::string::npos) << what;
    EXPECT_NE(what.find("N = 100"), std::string::npos) << what;
  }
  EXPECT_FALSE(lab.hasOwnDesign(7));
}

// --plant-config P=FILE: one plant id, '=', a file; anything else is refused naming the text.
// The model_free law through the learner: learning trial 0 asks for adjoint trial 1 with the
// input alpha J E_0 (U_0 = 0); from the adjoint trial's records it computes U_1 = beta Tu^T
// E_0 for learning trial 2 of iteration 1. The reference for Tu^T E_0 is the lifted Tu of
// the closed loop the records are simulated with (the same model: the measurement is exact
// to rounding; bound 1e-9 of max|U_1|). A learner restarted while it waits for the adjoint
// trial publishes the same adjoint input again and continues to the same U_1.
TEST(LearnerCoreModelFree, AsksForAnAdjointTrialAndLearnsTheMeasuredGradient) {
  ExperimentConfig cfg = shortConfig();
  cfg.ilc.law = IlcLaw::kModelFree;
  cfg.ilc.model_free.step = 50.0;
  cfg.ilc.model_free.probe = 0.3;
  LearnerCore core(cfg);
  const ExperimentDesign& d = design();
  const int N = d.N;
  const Eigen::VectorXd zeros = Eigen::VectorXd::Zero(N);
  EXPECT_EQ(core.initialInput(0).purpose(), ilc::TRIAL_LEARNING);
  core.onPlantTrial(plantTrial(0, 0, zeros));
  const Outcome probe = core.onEstimateTrial(estimateTrial(0, 0, zeros));
  ASSERT_EQ(probe.disposition, Disposition::kUpdated) << probe.reason();
  EXPECT_EQ(probe.input->iteration(), 1);
  EXPECT_EQ(probe.input->purpose(), ilc::TRIAL_ADJOINT);
  EXPECT_EQ(probe.input->learning_iteration(), 0);
  EXPECT_EQ(core.iteration(0), 1);
  EXPECT_EQ(core.purpose(0), ilc::TRIAL_ADJOINT);
  EXPECT_EQ(core.learningIteration(0), 0);
  const Eigen::VectorXd E0 = d.ref_out - simulatedArmAngle(zeros).tail(N);
  const double alpha = 0.3 / E0.cwiseAbs().maxCoeff();
  const Eigen::VectorXd u_adj = inputOf(probe);
  EXPECT_NEAR(u_adj.cwiseAbs().maxCoeff(), 0.3, 1e-15);
  for (int t = 0; t < N; ++t) EXPECT_DOUBLE_EQ(u_adj(t), alpha * E0(N - 1 - t)) << "t = " << t;

  LearnerCore restarted(cfg);
  const ilc::IlcInput again = restarted.resume(0, 1, zeros, ilc::TRIAL_ADJOINT, 0, E0);
  EXPECT_EQ(again.u(), probe.input->u());
  EXPECT_EQ(again.purpose(), ilc::TRIAL_ADJOINT);

  core.onPlantTrial(plantTrial(0, 1, u_adj));
  const Outcome next = core.onEstimateTrial(estimateTrial(0, 1, u_adj));
  ASSERT_EQ(next.disposition, Disposition::kUpdated) << next.reason();
  EXPECT_EQ(next.input->iteration(), 2);
  EXPECT_EQ(next.input->purpose(), ilc::TRIAL_LEARNING);
  EXPECT_EQ(next.input->learning_iteration(), 1);
  const Eigen::VectorXd U1 = inputOf(next);
  const Eigen::VectorXd want = 50.0 * d.arm.Tu.transpose() * E0;
  EXPECT_LE((U1 - want).cwiseAbs().maxCoeff(), 1e-9 * want.cwiseAbs().maxCoeff());
  EXPECT_EQ(core.input(0), U1);
  EXPECT_EQ(core.pendingError(0).size(), 0);

  restarted.onPlantTrial(plantTrial(0, 1, u_adj));
  const Outcome resumed = restarted.onEstimateTrial(estimateTrial(0, 1, u_adj));
  ASSERT_EQ(resumed.disposition, Disposition::kUpdated) << resumed.reason();
  EXPECT_EQ(resumed.input->u(), next.input->u());

  // Resuming an adjoint trial needs E, and a law that has adjoint trials.
  EXPECT_THROW(restarted.resume(0, 1, zeros, ilc::TRIAL_ADJOINT, 0), std::invalid_argument);
  EXPECT_THROW(restarted.resume(0, 0, zeros, ilc::TRIAL_ADJOINT, 0, E0), std::invalid_argument);
  LearnerCore plain(shortConfig());
  EXPECT_THROW(plain.resume(0, 1, zeros, ilc::TRIAL_ADJOINT, 0, E0), std::invalid_argument);
}

TEST(ParsePlantConfig, OnePlantAndAFile) {
  EXPECT_EQ(parsePlantConfig("3=/tmp/rig3.yaml"),
            (std::pair<std::uint32_t, std::string>{3, "/tmp/rig3.yaml"}));
  EXPECT_EQ(parsePlantConfig("0=a=b.yaml").second, "a=b.yaml");
  for (const char* bad : {"3", "3=", "=x.yaml", "0-3=x.yaml", "1,2=x.yaml", "p=x.yaml"}) {
    SCOPED_TRACE(bad);
    try {
      (void)parsePlantConfig(bad);
      FAIL() << "accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("'") + bad + "'"), std::string::npos)
          << e.what();
    }
  }
}

}  // namespace
}  // namespace flexarm::learner
