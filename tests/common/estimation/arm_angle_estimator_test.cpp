#include "estimation/arm_angle_estimator.hpp"

#include <gtest/gtest.h>

#include "control/closed_loop.hpp"
#include "control/lqg.hpp"
#include "reference/s_curve.hpp"

namespace flexarm {
namespace {

// A noise-free trial of the nominal closed loop (no ILC): the true states, sampled.
struct Trial {
  std::vector<ArmSensorReading> readings;
  std::vector<double> theta_a, dtheta_a, dtheta_m;
};

Trial nominalTrial() {
  const FlexibleJointParams p;
  const LqgDesign lqg = designLqg(p, 0.016, LqgWeights{});
  const ClosedLoop cl = composeClosedLoop(p, 0.016, lqg);
  const Eigen::VectorXd r = sampleSCurve(SCurveSpec{}, 0.016).angle;
  Trial t;
  Eigen::VectorXd z = Eigen::VectorXd::Zero(8);
  for (Eigen::Index k = 0; k < r.size(); ++k) {
    t.readings.push_back({cl.C_motor.dot(z), cl.C_arm_acc.dot(z), z(0)});
    t.theta_a.push_back(z(0));
    t.dtheta_a.push_back(z(1));
    t.dtheta_m.push_back(z(3));
    z = cl.A * z + cl.B_ref * r(k);
  }
  return t;
}

double rmsDiff(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return std::sqrt(s / static_cast<double>(a.size()));
}

std::vector<double> run(ArmAngleEstimator& e, const Trial& t) {
  std::vector<double> out;
  for (const auto& s : t.readings) out.push_back(e.step(s));
  return out;
}

// Eq. (10) on the nominal plant: theta_a_hat - theta_a = -(b/k)(dtheta_m/r - dtheta_a) exactly
// (the joint damping it neglects; paper_setup.README.md). Checked to 1e-12 rad.
TEST(AccelerometerEstimator, ErrorIsTheNeglectedDampingTerm) {
  const Trial t = nominalTrial();
  AccelerometerEstimator e{ArmEstimatorParams{}};
  const std::vector<double> est = run(e, t);
  const double b_over_k = 0.0924 / 35.1;
  for (std::size_t i = 0; i < est.size(); ++i)
    EXPECT_NEAR(est[i] - t.theta_a[i], -b_over_k * (t.dtheta_m[i] / 5.0 - t.dtheta_a[i]), 1e-12);
}

// R2 is the knob: small R2 leans on the accelerometer and approaches eq. (10) (exactly so
// when eq. (7) has no arm friction: a noise-free y pins theta_a = theta_k - (Ja/k) y - (fa/k)
// dtheta_a); large R2 ignores it and approaches the model estimate. Each limit is at least 10x
// closer to its counterpart than the two counterparts are to each other.
TEST(KalmanArmEstimator, R2InterpolatesBetweenAccelerometerAndModel) {
  const Trial t = nominalTrial();
  ArmEstimatorParams p;
  AccelerometerEstimator acc(p);
  ModelArmEstimator model(p);
  const std::vector<double> e_acc = run(acc, t), e_model = run(model, t);
  p.R2 = 1e10;
  KalmanArmEstimator large(p);
  p.R2 = 1e-10;
  p.fa = 0.0;
  KalmanArmEstimator small(p);
  const std::vector<double> e_small = run(small, t), e_large = run(large, t);
  const double gap = rmsDiff(e_acc, e_model);
  ASSERT_GT(gap, 1e-6);
  EXPECT_LT(rmsDiff(e_small, e_acc), 0.1 * gap);
  EXPECT_LT(rmsDiff(e_large, e_model), 0.1 * gap);
}

// Both model-based estimates follow the true arm angle on the nominal plant within 1 % of the
// motion (1.5 rad).
TEST(KalmanArmEstimator, TracksTheArmOnTheNominalPlant) {
  const Trial t = nominalTrial();
  KalmanArmEstimator k{ArmEstimatorParams{}};
  EXPECT_LT(rmsDiff(run(k, t), t.theta_a), 0.015);
}

TEST(ArmAngleEstimator, NonFiniteInputGivesNaNAndResetRestarts) {
  ArmEstimatorParams p;
  for (const char* kind : {"accelerometer", "kalman", "model", "encoder"}) {
    auto e = makeArmAngleEstimator(kind, p);
    EXPECT_EQ(e->name(), kind);
    ArmSensorReading bad{std::nan(""), std::nan(""), std::nan("")};
    EXPECT_TRUE(std::isnan(e->step(bad))) << kind;
    e->reset();
    EXPECT_NEAR(e->step(ArmSensorReading{}), 0.0, 1e-15) << kind;
  }
  EXPECT_THROW(makeArmAngleEstimator("gyro", p), std::invalid_argument);
  p.R2 = 0.0;
  EXPECT_THROW(KalmanArmEstimator{p}, std::invalid_argument);
}

}  // namespace
}  // namespace flexarm
