// Sample times from the report's 16 ms down to 1e-4 s: the config accepts them (and nothing
// faster, nor a trial longer than a record holds), the LQG and ILC designs redo the
// discretisation for them, and the simulated rig under that LQG follows the reference.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "config/experiment_config.hpp"
#include "control/lqg.hpp"
#include "config/experiment_design.hpp"
#include "control/closed_loop.hpp"
#include "model/rig_simulator.hpp"
#include "reference/s_curve.hpp"

namespace flexarm {
namespace {

std::string paperYaml() {
  std::ifstream in(FLEXARM_SOURCE_DIR "/deploy/config/paper.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The paper's configuration with sample_time (and optionally the duration) replaced.
ExperimentConfig configAt(const std::string& T, const std::string& duration = "") {
  std::string text =
      std::regex_replace(paperYaml(), std::regex(R"(sample_time:\s*0\.016)"), "sample_time: " + T);
  if (!duration.empty())
    text = std::regex_replace(text, std::regex(R"(duration:\s*6\.0)"), "duration: " + duration);
  // The identification stage's own record (100 s) holds at most 65535 samples too: 6 s of it.
  text = std::regex_replace(text, std::regex(R"(identification:\s*\{duration:\s*[0-9.]+)"),
                            "identification: {duration: 6");
  return parseExperimentConfig(text);
}

double spectralRadius(const Eigen::MatrixXd& A) {
  Eigen::EigenSolver<Eigen::MatrixXd> es(A, /*computeEigenvectors=*/false);
  EXPECT_EQ(es.info(), Eigen::Success);
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

class SampleTime : public ::testing::TestWithParam<double> {};

TEST_P(SampleTime, TheConfigTakesItAndNCountsTheSamples) {
  const double T = GetParam();
  std::ostringstream text;
  text << T;
  const ExperimentConfig cfg = configAt(text.str());
  EXPECT_DOUBLE_EQ(cfg.sample_time, T);
  EXPECT_EQ(cfg.trialSamples(), static_cast<int>(std::lround(6.0 / T)));  // 6 s trials
  EXPECT_LE(cfg.trialSamples() + 1, kMaxTrialSamples);
}

TEST_P(SampleTime, TheLqgIsRedesignedAndStable) {
  const double T = GetParam();
  const ExperimentConfig cfg = configAt(std::to_string(T));
  const LqgDesign d = designLqg(cfg.model, T, cfg.lqg);
  // ZOH of the same model at a shorter period: Ad -> I as T -> 0, every pole inside the unit
  // circle, controller and observer alike, and the closed loop with the true plant as well.
  EXPECT_LT(d.controller_poles.cwiseAbs().maxCoeff(), 1.0);
  EXPECT_LT(d.observer_poles.cwiseAbs().maxCoeff(), 1.0);
  EXPECT_GT(d.controller_poles.cwiseAbs().minCoeff(), 0.0);
  const ClosedLoop cl = composeClosedLoop(cfg.simulator.plant, T, d);
  EXPECT_LT(spectralRadius(cl.A), 1.0);
  // The slowest closed-loop mode is a continuous-time property: |lambda| = exp(-sigma T) with
  // the same decay rate sigma at every T. Its T-scaled log stays within a factor 3 of the
  // 16 ms design's (the weights are per sample, so the designs differ, but not by orders).
  const ExperimentConfig ref = configAt("0.016");
  const LqgDesign d16 = designLqg(ref.model, 0.016, ref.lqg);
  const double sigma16 = -std::log(d16.controller_poles.cwiseAbs().maxCoeff()) / 0.016;
  const double sigma = -std::log(d.controller_poles.cwiseAbs().maxCoeff()) / T;
  EXPECT_GT(sigma, sigma16 / 3.0) << "T = " << T;
  EXPECT_LT(sigma, sigma16 * 3.0) << "T = " << T;
}

TEST_P(SampleTime, TheIlcIsDesignedForTheTrialsSamples) {
  const double T = GetParam();
  const ExperimentConfig cfg = configAt(std::to_string(T));
  const ExperimentDesign d = designExperiment(cfg);  // the riccati solver: O(N)
  ASSERT_NE(d.updater, nullptr);
  EXPECT_EQ(d.N, cfg.trialSamples());
  EXPECT_EQ(d.updater->samples(), d.N);
  EXPECT_EQ(d.ref_out.size(), d.N);
  // U_1 from U_0 = 0 and the error of trial 0 as the reference itself: finite, the right size.
  const Eigen::VectorXd u1 = d.updater->update(Eigen::VectorXd::Zero(d.N), d.ref_out);
  ASSERT_EQ(u1.size(), d.N);
  EXPECT_TRUE(u1.allFinite());
}

TEST_P(SampleTime, TheSimulatedRigFollowsTheReference) {
  // The rig with its imperfections (quantised encoders, accelerometer noise, friction) under
  // the LQG designed for T, over one 6 s trial without ILC. The report's trial 0 at 16 ms has
  // max|e0| = 0.1855 rad (README); at a faster rate the error stays of that order (below
  // 0.5 rad) and the arm comes to rest at the final angle 1.5 rad within 0.05 rad.
  const double T = GetParam();
  const ExperimentConfig cfg = configAt(std::to_string(T));
  const LqgDesign d = designLqg(cfg.model, T, cfg.lqg);
  LqgController lqg(d);
  RigSimulator rig(cfg.simulator, T);
  rig.reset(0);
  const SCurve ref = sampleSCurve(cfg.reference, T);
  const int N = cfg.trialSamples();
  double max_error = 0.0;
  double last = 0.0;
  for (int t = 0; t <= N; ++t) {
    const RigMeasurement m = rig.measure();
    max_error = std::max(max_error, std::abs(ref.angle(t) - m.theta_a_encoder));
    last = m.theta_a_encoder;
    if (t == N) break;
    const LqgController::Step s = lqg.step(m.theta_m, ref.angle(t), 0.0);
    ASSERT_TRUE(s.ok) << "t = " << t;
    rig.apply(s.u_fb);
  }
  EXPECT_LT(max_error, 0.5) << "T = " << T;
  EXPECT_NEAR(last, 1.5, 0.05) << "T = " << T;
}

INSTANTIATE_TEST_SUITE_P(FromTheReportsDown, SampleTime, ::testing::Values(0.016, 1e-3, 1e-4));

TEST(SampleTimeLimits, FasterThan1e4sOrLongerThanARecordIsAnError) {
  try {
    configAt("5e-05");
    FAIL() << "5e-05 s accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "sample_time");
    EXPECT_NE(std::string(e.what()).find(">= 1e-4"), std::string::npos) << e.what();
  }
  // 7 s at 1e-4 s is 70000 samples: more than a record's 65536 values.
  try {
    configAt("0.0001", "7.0");
    FAIL() << "70000 samples accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "sample_time");
    EXPECT_NE(std::string(e.what()).find("70000"), std::string::npos) << e.what();
  }
  // 6 s at 1e-4 s (60000 samples) fits.
  EXPECT_EQ(configAt("0.0001").trialSamples(), 60000);
}

}  // namespace
}  // namespace flexarm
