// The estimator study's experiment and verdict (tools/study/estimator_study.hpp).
#include "study/estimator_study.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace flexarm::study {
namespace {

ExperimentConfig paper() {
  return loadExperimentConfig(std::string(FLEXARM_SOURCE_DIR) + "/deploy/config/paper.yaml");
}

double relMaxDiff(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff();
}

// On the ideal rig (exact ZOH, no noise, no quantisation) the time-domain experiment of
// RigSimulator + LqgController + eq. (10) estimator + the ILC update is linear, so its max|e_k|
// must equal the lifted prediction computed independently through the 8-state closed loop of
// composeClosedLoop (TrialChannel simulations). The true plant differs from the model (k 10 %
// low) so that the prediction's use of the true loop is exercised. Tolerance 1e-9 relative:
// rounding over 6 trials of 375 samples.
TEST(EstimatorStudy, IdealRigMatchesTheLinearPrediction) {
  ExperimentConfig cfg = paper();
  cfg.simulator.imperfections = false;
  cfg.simulator.plant.k *= 0.9;
  const ExperimentDesign d = designExperiment(cfg);
  for (double e : {0.0, 0.3, -0.4}) {
    const StudyCaseResult r = runStudyCase(cfg, d, StudyCase{"accelerometer", e, 0.0}, 5);
    ASSERT_TRUE(r.has_prediction);
    ASSERT_EQ(r.max_error.size(), 6);
    ASSERT_EQ(r.predicted_max_error.size(), 6);
    EXPECT_LT(relMaxDiff(r.max_error, r.predicted_max_error), 1e-9) << "e = " << e;
    EXPECT_LT(r.predicted_spectral_radius, 1.0);
    EXPECT_LT(r.max_error(5), 0.2 * r.max_error(0)) << "the ILC must learn, e = " << e;
  }
}

// With the model as the plant and no Ja/k error the prediction is the design tool's
// estimate-driven one (predictNominal(d, K, true)); same tolerance and reason as above.
TEST(EstimatorStudy, NominalCaseIsTheDesignsEstimateDrivenPrediction) {
  ExperimentConfig cfg = paper();
  cfg.simulator.imperfections = false;
  const ExperimentDesign d = designExperiment(cfg);
  const StudyCaseResult r = runStudyCase(cfg, d, StudyCase{"accelerometer", 0.0, 0.0}, 4);
  const IlcPrediction p = predictNominal(d, 4, true);
  EXPECT_LT(relMaxDiff(r.max_error, p.max_error), 1e-9);
}

// The Ja/k error changes the eq. (10) estimate: trial 0 runs without ILC, so the motion is the
// same in every case and only the estimate differs; with a 50 % error its rms error must grow.
TEST(EstimatorStudy, JaOverKErrorReachesTheEstimate) {
  const ExperimentConfig cfg = paper();
  const ExperimentDesign d = designExperiment(cfg);
  const StudyCaseResult nominal = runStudyCase(cfg, d, StudyCase{"accelerometer", 0.0, 0.0}, 0);
  const StudyCaseResult off = runStudyCase(cfg, d, StudyCase{"accelerometer", 0.5, 0.0}, 0);
  EXPECT_DOUBLE_EQ(nominal.max_error(0), off.max_error(0));  // same motion, same noise
  EXPECT_GT(off.estimate_rms_error(0), 1.2 * nominal.estimate_rms_error(0));
}

TEST(EstimatorStudy, KalmanUsesTheGivenR2OrTheConfigured) {
  const ExperimentConfig cfg = paper();
  const ExperimentDesign d = designExperiment(cfg);
  EXPECT_EQ(runStudyCase(cfg, d, StudyCase{"kalman", 0.0, 1e3}, 0).R2, 1e3);
  EXPECT_EQ(runStudyCase(cfg, d, StudyCase{"kalman", 0.0, 0.0}, 0).R2, cfg.estimator.R2);
  EXPECT_FALSE(runStudyCase(cfg, d, StudyCase{"kalman", 0.0, 0.0}, 0).has_prediction);
}

void expectInvalid(const StudyCase& c, int iterations, const std::string& field) {
  const ExperimentConfig cfg = paper();
  const ExperimentDesign d = designExperiment(cfg);
  try {
    (void)runStudyCase(cfg, d, c, iterations);
    FAIL() << "expected std::invalid_argument naming " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(EstimatorStudy, BadCasesNameTheField) {
  expectInvalid(StudyCase{"encoder", 0.0, 0.0}, 1, "estimator");
  expectInvalid(StudyCase{"accelerometer", -1.0, 0.0}, 1, "ja_over_k_error");
  expectInvalid(StudyCase{"kalman", 0.0, std::nan("")}, 1, "R2");
  expectInvalid(StudyCase{"accelerometer", 0.0, 0.0}, -1, "iterations");
}

StudyCaseResult synthetic(const std::string& est, double e, double est_rms, double first,
                          double last, double last_rms) {
  StudyCaseResult r;
  r.c = StudyCase{est, e, 0.0};
  r.max_error = Eigen::Vector2d(first, last);
  r.rms_error = Eigen::Vector2d(first / 2, last_rms);
  r.estimate_rms_error = Eigen::Vector2d(est_rms, est_rms);
  r.max_error_estimate = r.max_error;
  return r;
}

// Each leg of the criterion, on hand-made numbers: nominal final max 1e-2, final rms 4e-3,
// estimate rms 1e-3.
TEST(EstimatorStudy, VerdictJudgesEachLeg) {
  const StudyCaseResult nominal = synthetic("accelerometer", 0.0, 1e-3, 0.2, 1e-2, 4e-3);
  // +50 %: final 1.4e-2 (1.4 x <= 1.5), estimate rms + 2e-3 < 4e-3: holds.
  StudyVerdict v = judgeSweep({synthetic("accelerometer", 0.5, 3e-3, 0.2, 1.4e-2, 5e-3), nominal});
  EXPECT_TRUE(v.holds);
  EXPECT_NEAR(v.final_error_ratio, 1.4, 1e-12);
  EXPECT_NEAR(v.estimate_rms_ratio, 3.0, 1e-12);
  EXPECT_NEAR(v.estimate_rms_increase, 2e-3, 1e-15);
  // final 1.6 x: fails.
  v = judgeSweep({synthetic("accelerometer", 0.5, 1e-3, 0.2, 1.6e-2, 5e-3), nominal});
  EXPECT_FALSE(v.holds);
  // estimate rms + 5e-3 > 4e-3: fails.
  v = judgeSweep({synthetic("accelerometer", 0.5, 6e-3, 0.2, 1e-2, 5e-3), nominal});
  EXPECT_FALSE(v.holds);
  // diverging case (last >= first): fails.
  v = judgeSweep({synthetic("accelerometer", 0.5, 1e-3, 1e-2, 1e-2, 5e-3), nominal});
  EXPECT_FALSE(v.converged);
  EXPECT_FALSE(v.holds);
}

TEST(EstimatorStudy, VerdictRejectsMalformedSweeps) {
  const StudyCaseResult a = synthetic("accelerometer", 0.0, 1e-3, 0.2, 1e-2, 4e-3);
  EXPECT_THROW(judgeSweep({}), std::invalid_argument);
  EXPECT_THROW(judgeSweep({a, synthetic("kalman", 0.1, 1e-3, 0.2, 1e-2, 4e-3)}),
               std::invalid_argument);
  EXPECT_THROW(judgeSweep({synthetic("accelerometer", 0.1, 1e-3, 0.2, 1e-2, 4e-3)}),
               std::invalid_argument);
}

}  // namespace
}  // namespace flexarm::study
