#include "model/rig_simulator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "model/discretize.hpp"
#include "model/flexible_joint.hpp"

namespace flexarm {
namespace {

constexpr double kT = 0.016;
constexpr double kTwoPi = 6.283185307179586476925286766559;

SimulatorSettings idealSettings() {
  SimulatorSettings s;  // defaults: friction 0.002, noise 0.05, 4096 counts
  s.imperfections = false;
  return s;
}

// Imperfections on, but only the imperfection under test switched on.
SimulatorSettings quietSettings() {
  SimulatorSettings s;
  s.imperfections = true;
  s.accel_noise_std = 0.0;
  s.accel_bias = 0.0;
  s.coulomb_friction = 0.0;
  return s;
}

// A test input: a slow sine with excursions beyond u_max = 10 V.
double testInput(int t) { return 12.0 * std::sin(0.05 * t) + (t == 50 ? 20.0 : 0.0); }

// Expected values: x(t+1) = Ad x(t) + Bd u(t) with [Ad, Bd] = c2dZoh(A, B, T) computed here,
// independently of the simulator; the outputs are x(2), x(0) and A.row(1) x. Tolerance 1e-12
// absolute (the only difference may be the order of floating-point operations).
TEST(RigSimulator, WithoutImperfectionsEqualsZohModelStepByStep) {
  const SimulatorSettings s = idealSettings();
  RigSimulator sim(s, kT);
  EXPECT_FALSE(sim.frictionActive());
  const FlexibleJointModel m = flexibleJointModel(s.plant);
  const DiscreteModel d = c2dZoh(m.A, m.B, kT);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(4);
  for (int t = 0; t < 400; ++t) {
    const RigMeasurement y = sim.measure();
    EXPECT_NEAR(y.theta_m, x(2), 1e-12) << "t = " << t;
    EXPECT_NEAR(y.theta_a_encoder, x(0), 1e-12) << "t = " << t;
    EXPECT_NEAR(y.arm_acc, m.A.row(1).dot(x), 1e-12) << "t = " << t;
    const double u = testInput(t);
    EXPECT_EQ(sim.apply(u), u) << "no saturation without imperfections, t = " << t;
    x = d.Ad * x + d.Bd * u;
    for (int i = 0; i < 4; ++i) ASSERT_NEAR(sim.state()(i), x(i), 1e-12) << "t = " << t;
  }
  // The trajectory is not trivially zero.
  EXPECT_GT(x.cwiseAbs().maxCoeff(), 0.1);
}

// Quantisation step 2 pi / 4096 on the motor, 2 pi / 1024 on the arm: an angle 0.49 steps
// above count j reads j steps, 0.51 steps above reads j + 1 (round to nearest).
TEST(RigSimulator, EncodersRoundToTheNearestCount) {
  SimulatorSettings s = quietSettings();
  s.motor_counts_per_rev = 4096;
  s.arm_counts_per_rev = 1024;
  RigSimulator sim(s, kT);
  const double qm = kTwoPi / 4096.0;
  const double qa = kTwoPi / 1024.0;
  for (int j : {-2049, -7, -1, 0, 1, 3, 100, 4095, 9000}) {
    sim.setState(Eigen::Vector4d((j + 0.49) * qa, 0.0, (j + 0.49) * qm, 0.0));
    RigMeasurement y = sim.measure();
    EXPECT_NEAR(y.theta_m, j * qm, 1e-12) << "j = " << j;
    EXPECT_NEAR(y.theta_a_encoder, j * qa, 1e-12) << "j = " << j;
    sim.setState(Eigen::Vector4d((j + 0.51) * qa, 0.0, (j + 0.51) * qm, 0.0));
    y = sim.measure();
    EXPECT_NEAR(y.theta_m, (j + 1) * qm, 1e-12) << "j = " << j;
    EXPECT_NEAR(y.theta_a_encoder, (j + 1) * qa, 1e-12) << "j = " << j;
  }
  // A fine sweep over 10 motor counts: the distinct readings are exactly 2 pi / 4096 apart.
  std::set<double> readings;
  for (int i = 0; i <= 1000; ++i) {
    sim.setState(Eigen::Vector4d(0.0, 0.0, 1.0 + 10.0 * qm * i / 1000.0, 0.0));
    readings.insert(sim.measure().theta_m);
  }
  ASSERT_GE(readings.size(), 10u);
  ASSERT_LE(readings.size(), 11u);
  for (auto it = std::next(readings.begin()); it != readings.end(); ++it)
    EXPECT_NEAR(*it - *std::prev(it), qm, 1e-12);
}

// At rest the true arm acceleration is 0, so arm_acc = bias + noise. With n = 20000 samples the
// sample standard deviation has a relative standard error of 1/sqrt(2 n) = 0.5 %: the stated
// tolerance of 5 % (relative) is 10 standard errors. The mean's standard error is
// sigma / sqrt(n) = 3.5e-4; tolerance 5 of them.
TEST(RigSimulator, AccelerometerNoiseHasTheConfiguredStdAndBias) {
  SimulatorSettings s = quietSettings();
  s.accel_noise_std = 0.05;
  s.accel_bias = 0.3;
  RigSimulator sim(s, kT);
  sim.reset(7);
  const int n = 20000;
  double sum = 0.0, sum_sq = 0.0;
  for (int i = 0; i < n; ++i) {
    const double a = sim.measure().arm_acc;
    sum += a;
    sum_sq += a * a;
  }
  const double mean = sum / n;
  const double std_dev = std::sqrt((sum_sq - n * mean * mean) / (n - 1));
  EXPECT_NEAR(mean, 0.3, 5.0 * 0.05 / std::sqrt(double(n)));
  EXPECT_NEAR(std_dev / 0.05, 1.0, 0.05);
}

TEST(RigSimulator, SaturationClampsTheAppliedInput) {
  SimulatorSettings s = quietSettings();
  s.u_max = 10.0;
  RigSimulator sim(s, kT);
  EXPECT_EQ(sim.apply(25.0), 10.0);
  // From x = 0 the state after one period is Bd * 10 (the clamped input), not Bd * 25.
  const FlexibleJointModel m = flexibleJointModel(s.plant);
  const DiscreteModel d = c2dZoh(m.A, m.B, kT);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(sim.state()(i), 10.0 * d.Bd(i, 0), 1e-12);
  EXPECT_EQ(sim.apply(-25.0), -10.0);
  EXPECT_EQ(sim.apply(3.5), 3.5);
  EXPECT_EQ(sim.apply(-10.0), -10.0);
}

// While dtheta_m stays well above eps = 1e-3 rad/s, tanh(dtheta_m / eps) = 1 to double
// precision and the friction torque is the constant -Fc on the motor equation, which is the
// input B * (-Fc / ktau). So the friction run must equal the exact ZOH model driven by
// u - Fc / ktau. Tolerance 1e-9 absolute: RK4's global error with h * rho(A) ~ 0.01 is below
// 1e-12 relative on states of order 1.
TEST(RigSimulator, CoulombFrictionActsAsAConstantOpposingTorqueWhileSpinning) {
  SimulatorSettings s = quietSettings();
  s.coulomb_friction = 0.002;
  RigSimulator sim(s, kT);
  ASSERT_TRUE(sim.frictionActive());
  ASSERT_GE(sim.substeps(), RigSimulator::kMinSubsteps);
  const Eigen::Vector4d x0(0.0, 0.0, 0.0, 10.0);
  sim.setState(x0);
  const FlexibleJointModel m = flexibleJointModel(s.plant);
  const DiscreteModel d = c2dZoh(m.A, m.B, kT);
  Eigen::VectorXd x = x0;
  const double u = 0.5;
  const double u_friction = -s.coulomb_friction / s.plant.ktau;
  for (int t = 0; t < 3; ++t) {
    sim.apply(u);
    x = d.Ad * x + d.Bd * (u + u_friction);
    ASSERT_GT(sim.state()(3), 0.1) << "the motor must keep spinning for the comparison";
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(sim.state()(i), x(i), 1e-9) << "t = " << t;
  }
}

// A free-spinning arm (u = 0, motor and arm turning together at 5 rad/s on the motor side, the
// spring relaxed) slows down faster with Coulomb friction than without: over the first ten
// periods, while it keeps turning forward, the motor rate and the angle travelled are smaller at
// every sample, and it comes to rest at a smaller angle. Without friction the rest angle is
// about 0.425 rad; the margin of 0.02 rad is half the difference this friction (0.02 N m, ten
// times the default) makes.
TEST(RigSimulator, CoulombFrictionDeceleratesAFreeSpinningMotor) {
  SimulatorSettings with = quietSettings();
  with.coulomb_friction = 0.02;
  SimulatorSettings without = quietSettings();
  RigSimulator a(with, kT), b(without, kT);
  ASSERT_TRUE(a.frictionActive());
  ASSERT_FALSE(b.frictionActive());
  const double omega = 5.0;
  const Eigen::Vector4d x0(0.0, omega / with.plant.r, 0.0, omega);
  a.setState(x0);
  b.setState(x0);
  for (int t = 0; t < 10; ++t) {
    a.apply(0.0);
    b.apply(0.0);
    ASSERT_GT(a.state()(3), 0.1) << "t = " << t;
    EXPECT_LT(a.state()(3), b.state()(3)) << "t = " << t;
    EXPECT_LT(a.state()(2), b.state()(2)) << "t = " << t;
  }
  for (int t = 10; t < 60; ++t) {
    a.apply(0.0);
    b.apply(0.0);
  }
  EXPECT_LT(std::abs(b.state()(3)), 0.01) << "at rest after 0.96 s";
  EXPECT_LT(a.state()(2), b.state()(2) - 0.02);
}

std::vector<RigMeasurement> runTrial(RigSimulator& sim, int trial, int samples) {
  sim.reset(trial);
  std::vector<RigMeasurement> out;
  for (int t = 0; t < samples; ++t) {
    out.push_back(sim.measure());
    sim.apply(testInput(t));
  }
  return out;
}

TEST(RigSimulator, SameSeedAndTrialReproduceDifferentTrialsDiffer) {
  SimulatorSettings s;  // defaults: every imperfection on
  s.imperfections = true;
  s.seed = 42;
  RigSimulator a(s, kT), b(s, kT);
  const auto a3 = runTrial(a, 3, 200);
  const auto b3 = runTrial(b, 3, 200);
  const auto a3_again = runTrial(a, 3, 200);  // reset(3) replays trial 3
  const auto a4 = runTrial(a, 4, 200);
  s.seed = 43;
  RigSimulator c(s, kT);
  const auto c3 = runTrial(c, 3, 200);
  int differ_trial = 0, differ_seed = 0;
  for (int t = 0; t < 200; ++t) {
    EXPECT_EQ(a3[t].arm_acc, b3[t].arm_acc) << "t = " << t;
    EXPECT_EQ(a3[t].theta_m, b3[t].theta_m) << "t = " << t;
    EXPECT_EQ(a3[t].theta_a_encoder, b3[t].theta_a_encoder) << "t = " << t;
    EXPECT_EQ(a3[t].arm_acc, a3_again[t].arm_acc) << "t = " << t;
    if (a3[t].arm_acc != a4[t].arm_acc) ++differ_trial;
    if (a3[t].arm_acc != c3[t].arm_acc) ++differ_seed;
  }
  // Continuous noise values coincide with probability 0.
  EXPECT_EQ(differ_trial, 200);
  EXPECT_EQ(differ_seed, 200);
}

void expectInvalid(const SimulatorSettings& s, double T, const std::string& field) {
  try {
    RigSimulator sim(s, T);
    ADD_FAILURE() << "no exception for " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(RigSimulator, RejectsInvalidSettingsNamingTheField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  expectInvalid(SimulatorSettings{}, 0.0, "T");
  expectInvalid(SimulatorSettings{}, nan, "T");
  SimulatorSettings s;
  s.plant.Ja = 0.0;
  expectInvalid(s, kT, "plant.Ja");
  s = SimulatorSettings{};
  s.plant.k = nan;
  expectInvalid(s, kT, "plant.k");
  s = SimulatorSettings{};
  s.motor_counts_per_rev = 0;
  expectInvalid(s, kT, "motor_counts_per_rev");
  s = SimulatorSettings{};
  s.arm_counts_per_rev = -4;
  expectInvalid(s, kT, "arm_counts_per_rev");
  s = SimulatorSettings{};
  s.accel_noise_std = -0.1;
  expectInvalid(s, kT, "accel_noise_std");
  s = SimulatorSettings{};
  s.accel_bias = nan;
  expectInvalid(s, kT, "accel_bias");
  s = SimulatorSettings{};
  s.u_max = 0.0;
  expectInvalid(s, kT, "u_max");
  s = SimulatorSettings{};
  s.coulomb_friction = -1e-3;
  expectInvalid(s, kT, "coulomb_friction");
}

TEST(RigSimulator, NonFiniteInputThrowsAndKeepsTheState) {
  RigSimulator sim(SimulatorSettings{}, kT);
  sim.apply(2.0);
  const Eigen::Vector4d before = sim.state();
  EXPECT_THROW(sim.apply(std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
  EXPECT_THROW(sim.apply(std::numeric_limits<double>::infinity()), std::invalid_argument);
  EXPECT_EQ(sim.state(), before);
}

TEST(RigSimulator, ResetReturnsToRest) {
  RigSimulator sim(SimulatorSettings{}, kT);
  for (int t = 0; t < 10; ++t) sim.apply(5.0);
  ASSERT_GT(sim.state().cwiseAbs().maxCoeff(), 0.0);
  sim.reset(2);
  EXPECT_EQ(sim.trial(), 2);
  EXPECT_EQ(sim.state(), Eigen::Vector4d::Zero().eval());
}

TEST(QuantizeAngle, RoundsToTheNearestCount) {
  const double q = kTwoPi / 4096.0;
  EXPECT_NEAR(quantizeAngle(0.4 * q, 4096), 0.0, 1e-15);
  EXPECT_NEAR(quantizeAngle(0.6 * q, 4096), q, 1e-15);
  EXPECT_NEAR(quantizeAngle(-0.6 * q, 4096), -q, 1e-15);
  EXPECT_NEAR(quantizeAngle(kTwoPi, 4096), kTwoPi, 1e-12);
}

}  // namespace
}  // namespace flexarm
