// LearnerCore without DDS: the update it publishes, the order of records, every refusal and
// the per-plant state.
#include "learner/learner_core.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "ilc/experiment_design.hpp"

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

const ExperimentDesign& design() {
  static const ExperimentDesign d = designExperiment(shortConfig());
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

ilc::PlantTrial plantTrial(std::uint32_t plant, std::int32_t trial, const Eigen::VectorXd& U) {
  const int N = design().N;
  const Eigen::VectorXd theta = simulatedArmAngle(U);
  ilc::PlantTrial t;
  t.plant_id(plant);
  t.trial(trial);
  t.outcome(ilc::TRIAL_COMPLETED);
  t.start_ns(1000);
  t.end_ns(2000);
  t.theta_m(toStd(5.0 * theta));
  t.arm_acc(std::vector<double>(N + 1, 0.0));
  t.theta_a_encoder(toStd(theta));
  t.u(toStd(U));
  return t;
}

ilc::EstimateTrial estimateTrial(std::uint32_t plant, std::int32_t trial,
                                 const Eigen::VectorXd& U) {
  ilc::EstimateTrial e;
  e.plant_id(plant);
  e.trial(trial);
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

class LearnerCoreTest : public ::testing::Test {
 protected:
  LearnerCoreTest() : core(shortConfig()) {}
  int N() const { return design().N; }
  Eigen::VectorXd zeros() const { return Eigen::VectorXd::Zero(N()); }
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
  ASSERT_EQ(other.onEstimateTrial(estimateTrial(0, 0, zeros())).disposition,
            Disposition::kHeld);
  const Outcome b = other.onPlantTrial(plantTrial(0, 0, zeros()));
  ASSERT_EQ(a.disposition, Disposition::kUpdated);
  ASSERT_EQ(b.disposition, Disposition::kUpdated);
  EXPECT_EQ(a.input->u(), b.input->u());  // same arithmetic, bit for bit
}

// Two iterations: U_2 = update(U_1, E_1) with E_1 from the trial run with U_1 (1e-12).
TEST_F(LearnerCoreTest, SecondIterationUsesTheHeldInput) {
  core.initialInput(0);
  core.onPlantTrial(plantTrial(0, 0, zeros()));
  const Eigen::VectorXd U1 = inputOf(core.onEstimateTrial(estimateTrial(0, 0, zeros())));
  core.onEstimateTrial(estimateTrial(0, 1, U1));
  const Outcome out = core.onPlantTrial(plantTrial(0, 1, U1));
  ASSERT_EQ(out.disposition, Disposition::kUpdated) << out.reason();
  EXPECT_EQ(out.input->iteration(), 2);
  EXPECT_LT((inputOf(out) - expectedNext(U1)).cwiseAbs().maxCoeff(), 1e-12);
}

TEST_F(LearnerCoreTest, TrialOtherThanTheCurrentIsIgnored) {
  core.initialInput(0);
  const Outcome future = core.onPlantTrial(plantTrial(0, 1, zeros()));
  EXPECT_EQ(future.disposition, Disposition::kIgnored);
  EXPECT_EQ(future.field, "trial");
  EXPECT_EQ(future.value, "1");
  EXPECT_NE(future.why.find("future"), std::string::npos) << future.why;
  EXPECT_FALSE(future.input);

  core.onPlantTrial(plantTrial(0, 0, zeros()));
  ASSERT_EQ(core.onEstimateTrial(estimateTrial(0, 0, zeros())).disposition,
            Disposition::kUpdated);
  // A duplicate of trial 0 after the update is stale and changes nothing.
  const Outcome stale = core.onEstimateTrial(estimateTrial(0, 0, zeros()));
  EXPECT_EQ(stale.disposition, Disposition::kIgnored);
  EXPECT_NE(stale.why.find("stale"), std::string::npos) << stale.why;
  EXPECT_EQ(core.onPlantTrial(plantTrial(0, 0, zeros())).disposition, Disposition::kIgnored);
  EXPECT_EQ(core.iteration(0), 1);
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
  // Nothing is held: the estimate alone does not complete a pair.
  EXPECT_EQ(core.onEstimateTrial(estimateTrial(0, 0, zeros())).disposition, Disposition::kHeld);
  EXPECT_EQ(core.iteration(0), 0);
}

TEST_F(LearnerCoreTest, WrongEstimateLengthIsRefusedNamingTheLength) {
  core.initialInput(0);
  core.onPlantTrial(plantTrial(0, 0, zeros()));
  ilc::EstimateTrial e = estimateTrial(0, 0, zeros());
  e.theta_a_hat().resize(60);
  const Outcome out = core.onEstimateTrial(e);
  EXPECT_EQ(out.disposition, Disposition::kRefused);
  EXPECT_EQ(out.field, "theta_a_hat.size");
  EXPECT_EQ(out.value, "60");
  EXPECT_NE(out.why.find("101"), std::string::npos) << out.why;
  EXPECT_EQ(core.iteration(0), 0);
}

TEST_F(LearnerCoreTest, NonFiniteEstimateIsRefusedNamingTheIndex) {
  core.initialInput(0);
  ilc::EstimateTrial e = estimateTrial(0, 0, zeros());
  e.theta_a_hat()[17] = std::numeric_limits<double>::quiet_NaN();
  e.missing({17, 18});
  const Outcome out = core.onEstimateTrial(e);
  EXPECT_EQ(out.disposition, Disposition::kRefused);
  EXPECT_EQ(out.field, "theta_a_hat[17]");
  EXPECT_EQ(out.why, "not finite");
  EXPECT_EQ(out.missing, (std::vector<std::uint32_t>{17, 18}));
  EXPECT_EQ(out.reason(), "theta_a_hat[17] = nan: not finite");
}

TEST_F(LearnerCoreTest, BadPlantRecordIsRefusedNamingTheField) {
  core.initialInput(0);
  ilc::PlantTrial shortened = plantTrial(0, 0, zeros());
  shortened.u().resize(99);
  Outcome out = core.onPlantTrial(shortened);
  EXPECT_EQ(out.disposition, Disposition::kRefused);
  EXPECT_EQ(out.field, "u.size");
  EXPECT_EQ(out.value, "99");

  ilc::PlantTrial infinite = plantTrial(0, 0, zeros());
  infinite.theta_m()[4] = std::numeric_limits<double>::infinity();
  out = core.onPlantTrial(infinite);
  EXPECT_EQ(out.disposition, Disposition::kRefused);
  EXPECT_EQ(out.field, "theta_m[4]");
  EXPECT_EQ(out.value, "inf");
}

TEST_F(LearnerCoreTest, RefusalDropsThePairAndTheRepeatedTrialUpdates) {
  core.initialInput(0);
  core.onPlantTrial(plantTrial(0, 0, zeros()));
  ilc::EstimateTrial bad = estimateTrial(0, 0, zeros());
  bad.theta_a_hat()[0] = std::numeric_limits<double>::infinity();
  ASSERT_EQ(core.onEstimateTrial(bad).disposition, Disposition::kRefused);
  // Trial 0 again: the first record of the repeat is held, not paired with the refused one.
  EXPECT_EQ(core.onEstimateTrial(estimateTrial(0, 0, zeros())).disposition, Disposition::kHeld);
  const Outcome out = core.onPlantTrial(plantTrial(0, 0, zeros()));
  ASSERT_EQ(out.disposition, Disposition::kUpdated);
  EXPECT_LT((inputOf(out) - expectedNext(zeros())).cwiseAbs().maxCoeff(), 1e-12);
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
  EXPECT_FALSE(out.input);
  EXPECT_EQ(core.iteration(0), 0);
  EXPECT_EQ(core.input(0), Eigen::VectorXd::Zero(100));
}

TEST_F(LearnerCoreTest, UnservedPlantIsReportedAsOtherPlant) {
  core.initialInput(0);
  const Outcome out = core.onPlantTrial(plantTrial(7, 0, zeros()));
  EXPECT_EQ(out.disposition, Disposition::kOtherPlant);
  EXPECT_EQ(out.field, "plant_id");
  EXPECT_EQ(out.value, "7");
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

TEST(FormatIndices, ListsAndTruncates) {
  EXPECT_EQ(formatIndices({}), "");
  EXPECT_EQ(formatIndices({3, 17, 18}), "3, 17, 18");
  EXPECT_EQ(formatIndices({1, 2, 3, 4}, 2), "1, 2, ... (2 more)");
}

}  // namespace
}  // namespace flexarm::learner
