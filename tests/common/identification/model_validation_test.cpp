#include "identification/model_validation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <random>
#include <stdexcept>

#include "model/discretize.hpp"
#include "rig_data.hpp"

namespace flexarm {
namespace {

constexpr double kT = 0.016;
constexpr double kPi = 3.14159265358979323846;

TEST(FitPercent, KnownValues) {
  const Eigen::VectorXd y = (Eigen::VectorXd(4) << 1, -1, 1, -1).finished();
  EXPECT_DOUBLE_EQ(fitPercent(y, y), 100.0);
  // y_hat = mean(y) = 0: ||y - y_hat|| = ||y - mean||, fit 0.
  EXPECT_DOUBLE_EQ(fitPercent(y, Eigen::VectorXd::Zero(4)), 0.0);
  // y_hat = y / 2: ||y - y_hat|| = ||y|| / 2, fit 50.
  EXPECT_DOUBLE_EQ(fitPercent(y, 0.5 * y), 50.0);
  EXPECT_THROW(fitPercent(Eigen::VectorXd::Ones(3), Eigen::VectorXd::Ones(3)),
               std::invalid_argument);
  EXPECT_THROW(fitPercent(y, Eigen::VectorXd::Zero(3)), std::invalid_argument);
}

// The true model on ideal-rig data that starts from a state other than the origin (the
// arm rotated, the motor spinning): the least-squares initial state makes the fit 100 % and
// reproduces that state.
TEST(SimulationFit, EstimatesTheInitialStateOfTheRecord) {
  const FlexibleJointParams truth{};
  RigSimulator sim(testing::paperRig(false), kT);
  sim.reset(0);
  const Eigen::Vector4d x0(0.4, 0.3, 2.0, 1.5);
  sim.setState(x0);
  PrbsSignal prbs(PrbsSpec{1.0, 0.3, 2});
  IdentificationData d;
  d.T = kT;
  d.u.resize(1000);
  d.y.resize(1000);
  for (int t = 0; t < 1000; ++t) {
    d.y(t) = sim.measure().theta_m;
    d.u(t) = sim.apply(prbs.next());
  }
  const SimulationFit fit = simulationFit(truth, 0.0, d);
  EXPECT_NEAR(fit.fit_percent, 100.0, 1e-6);
  EXPECT_LT((fit.x0 - x0).norm(), 1e-6 * x0.norm()) << fit.x0.transpose();
  // Without the initial state the same model is far off: the offset of theta_m stays.
  const Eigen::VectorXd from_zero = simulateMotorAngle(truth, kT, d.u, 0.0, Eigen::Vector4d::Zero());
  EXPECT_LT(fitPercent(d.y, from_zero), 90.0);
}

TEST(CorrelationTests, HandComputedValues) {
  // e = [1, 2, -1, 1]: sum e^2 = 7; r(1) = (2*1 + -1*2 + 1*-1) / 7 = -1/7;
  // r(2) = (-1*1 + 1*2) / 7 = 1/7. N = 4, z = 1: bound 0.5.
  const Eigen::VectorXd e = (Eigen::VectorXd(4) << 1, 2, -1, 1).finished();
  const CorrelationTest w = whitenessTest(e, 2, 1.0);
  ASSERT_EQ(w.correlation.size(), 2);
  EXPECT_EQ(w.first_lag, 1);
  EXPECT_DOUBLE_EQ(w.correlation(0), -1.0 / 7.0);
  EXPECT_DOUBLE_EQ(w.correlation(1), 1.0 / 7.0);
  EXPECT_DOUBLE_EQ(w.bound, 0.5);
  EXPECT_TRUE(w.passed);
  // u = [1, 0, 0, 1]: sum u^2 = 2, norm sqrt(14). r_eu(0) = (1 + 1) / sqrt(14);
  // r_eu(1) = sum e(t) u(t-1) = e(1) u(0) = 2 -> 2 / sqrt(14) ~ 0.53 > 0.5.
  const Eigen::VectorXd u = (Eigen::VectorXd(4) << 1, 0, 0, 1).finished();
  const CorrelationTest x = inputResidualTest(u, e, 1, 1.0);
  ASSERT_EQ(x.correlation.size(), 2);
  EXPECT_EQ(x.first_lag, 0);
  EXPECT_DOUBLE_EQ(x.correlation(0), 2.0 / std::sqrt(14.0));
  EXPECT_DOUBLE_EQ(x.correlation(1), 2.0 / std::sqrt(14.0));
  EXPECT_EQ(x.outside, 2);
  EXPECT_FALSE(x.passed);
}

// A white sequence stays inside the 99 % band far more often than an AR(1) one; with N = 20000
// an AR(1) with pole 0.5 has r(1) ~ 0.5, a hundred times the band's half-width 0.018.
TEST(CorrelationTests, TellWhiteFromColouredResiduals) {
  std::mt19937_64 rng(17);
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::Index n = 20000;
  Eigen::VectorXd white(n), coloured(n), u(n);
  double prev = 0.0;
  for (Eigen::Index t = 0; t < n; ++t) {
    white(t) = normal(rng);
    prev = 0.5 * prev + white(t);
    coloured(t) = prev;
    u(t) = normal(rng);
  }
  const CorrelationTest w = whitenessTest(white);
  EXPECT_LT(w.max_abs, 1.5 * w.bound);
  EXPECT_LE(w.outside, 2);
  const CorrelationTest c = whitenessTest(coloured);
  EXPECT_NEAR(c.correlation(0), 0.5, 0.02);
  EXPECT_FALSE(c.passed);
  // Residuals that contain the input delayed by 3 samples fail at lag 3.
  Eigen::VectorXd leaky = white;
  leaky.tail(n - 3) += 0.5 * u.head(n - 3);
  const CorrelationTest x = inputResidualTest(u, leaky);
  EXPECT_FALSE(x.passed);
  EXPECT_GT(std::abs(x.correlation(3)), 10.0 * x.bound);
  EXPECT_LT(inputResidualTest(u, white).max_abs, 1.5 * x.bound);
}

TEST(CorrelationTests, InvalidArgumentsAreRefused) {
  const Eigen::VectorXd e = Eigen::VectorXd::Ones(10);
  EXPECT_THROW(whitenessTest(e, 0), std::invalid_argument);
  EXPECT_THROW(whitenessTest(e, 10), std::invalid_argument);
  EXPECT_THROW(whitenessTest(Eigen::VectorXd::Zero(10), 2), std::invalid_argument);
  EXPECT_THROW(inputResidualTest(Eigen::VectorXd::Ones(9), e, 2), std::invalid_argument);
  EXPECT_THROW(whitenessTest(e, 2, 0.0), std::invalid_argument);
}

// At low frequency the arm follows the motor rigidly: G_m(s) ~ ktau / (s (J s + f)) with
// J = Jm + Ja / r^2, and the ZOH adds a delay of T/2. At w = 0.5 rad/s (w T = 0.008) the
// discrete response matches that to 0.5 % in magnitude and 0.5 degree in phase, and the arm
// angle is theta_m / r.
TEST(BodeData, LowFrequencyIsTheRigidBody) {
  const FlexibleJointParams p{};
  const double w = 0.5;
  const BodeData b = bodeData(p, kT, (Eigen::VectorXd(1) << w).finished());
  const double J = p.Jm + p.Ja / (p.r * p.r);
  const double mag = p.ktau / (w * std::sqrt(p.f * p.f + J * J * w * w));
  const double phase = -90.0 - std::atan(J * w / p.f) * 180.0 / kPi - w * kT / 2.0 * 180.0 / kPi;
  EXPECT_NEAR(b.magnitude_motor(0) / mag, 1.0, 5e-3);
  EXPECT_NEAR(b.phase_motor(0), phase, 0.5);
  EXPECT_NEAR(b.magnitude_arm(0) * p.r / b.magnitude_motor(0), 1.0, 5e-3);
}

// The motor sees the arm's own resonance as a notch: theta_m / u has the zeros of
// Ja s^2 + b s + k, at w = sqrt(k / Ja) = 18.82 rad/s with damping b / (2 sqrt(k Ja)) = 0.025,
// so |G_m| over the rigid-body response (above) is smallest there, to the grid's spacing
// (0.26 %). theta_a / theta_m = (b s + k) / (r (Ja s^2 + b s + k)): the arm's phase equals the
// motor's well below the notch and lags it by 180 degrees less atan(b w / k) (< 30 degrees up
// to pi / T, the damper's zero being at k / b = 380 rad/s) far above it.
TEST(BodeData, MotorShowsTheArmResonanceAsANotch) {
  const FlexibleJointParams p{};
  const Eigen::VectorXd grid = logFrequencyGrid(1.0, kPi / kT, 2000);
  const BodeData b = bodeData(p, kT, grid);
  const double J = p.Jm + p.Ja / (p.r * p.r);
  const Eigen::ArrayXd rigid =
      p.ktau / (grid.array() * (p.f * p.f + J * J * grid.array().square()).sqrt());
  Eigen::Index notch = 0;
  (b.magnitude_motor.array() / rigid).minCoeff(&notch);
  EXPECT_NEAR(grid(notch) / std::sqrt(p.k / p.Ja), 1.0, 3e-3) << grid(notch);
  EXPECT_NEAR(b.phase_arm(0) - b.phase_motor(0), 0.0, 1.0);
  const Eigen::Index last = grid.size() - 1;
  EXPECT_LT(b.phase_arm(last) - b.phase_motor(last), -140.0);
  EXPECT_GT(b.phase_arm(last) - b.phase_motor(last), -180.0);
}

TEST(BodeData, GridMustLieInTheNyquistBand) {
  const FlexibleJointParams p{};
  EXPECT_THROW(bodeData(p, kT, (Eigen::VectorXd(1) << 0.0).finished()), std::invalid_argument);
  EXPECT_THROW(bodeData(p, kT, (Eigen::VectorXd(1) << 300.0).finished()), std::invalid_argument);
  EXPECT_THROW(bodeData(p, kT, (Eigen::VectorXd(2) << 2.0, 1.0).finished()), std::invalid_argument);
  const Eigen::VectorXd g = logFrequencyGrid(0.5, 100.0, 5);
  EXPECT_DOUBLE_EQ(g(0), 0.5);
  EXPECT_DOUBLE_EQ(g(4), 100.0);
  EXPECT_NEAR(g(1) / g(0), g(2) / g(1), 1e-12);
  EXPECT_THROW(logFrequencyGrid(1.0, 1.0, 5), std::invalid_argument);
}

}  // namespace
}  // namespace flexarm
