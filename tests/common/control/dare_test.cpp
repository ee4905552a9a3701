#include "control/dare.hpp"

#include <gtest/gtest.h>

#include "control/lqr.hpp"
#include "model/discretize.hpp"
#include "model/flexible_joint.hpp"

namespace flexarm {
namespace {

DiscreteModel paperPlant() {
  const FlexibleJointModel m = flexibleJointModel(FlexibleJointParams{});
  return c2dZoh(m.A, m.B, 0.016);
}

// Scalar analytic case: x+ = a x + u, q = r = 1: P = a^2 P - a^2 P^2/(1 + P) + 1, i.e.
// P^2 - a^2 P - 1 = 0 for P > 0 ... with a = 1: P = (1 + sqrt(5)) / 2 (golden ratio).
TEST(SolveDare, ScalarGoldenRatio) {
  Eigen::MatrixXd A(1, 1), B(1, 1), Q(1, 1), R(1, 1);
  A << 1.0;
  B << 1.0;
  Q << 1.0;
  R << 1.0;
  const DareResult r = solveDare(A, B, Q, R);
  EXPECT_NEAR(r.P(0, 0), (1.0 + std::sqrt(5.0)) / 2.0, 1e-14);
}

// Property: the flexible plant (a pole at exactly z = 1, a lightly damped zero pair) with the
// report's weights. Residual below 1e-12 relative, closed loop strictly inside the unit circle.
TEST(SolveDare, FlexiblePlantResidualAndStability) {
  const DiscreteModel d = paperPlant();
  const Eigen::Matrix4d Q = Eigen::Vector4d(0, 0, 10, 0).asDiagonal();
  const Eigen::MatrixXd R = Eigen::MatrixXd::Identity(1, 1);
  const DareResult r = solveDare(d.Ad, d.Bd, Q, R);
  EXPECT_LT(dareResidual(d.Ad, d.Bd, Q, R, r.P) / r.P.norm(), 1e-12);
  EXPECT_LT(r.closed_loop_poles.cwiseAbs().maxCoeff(), 1.0);
  EXPECT_LT((r.P - r.P.transpose()).norm(), 1e-12 * r.P.norm());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(r.P);
  ASSERT_EQ(es.info(), Eigen::Success);
  EXPECT_GT(es.eigenvalues().minCoeff(), -1e-10 * r.P.norm());
}

// No stabilising solution: an unstable mode that B cannot reach must throw.
TEST(SolveDare, UnstabilisableThrows) {
  Eigen::MatrixXd A(2, 2), B(2, 1), Q = Eigen::MatrixXd::Identity(2, 2),
                           R = Eigen::MatrixXd::Identity(1, 1);
  A << 1.2, 0.0, 0.0, 0.5;
  B << 0.0, 1.0;
  EXPECT_THROW(solveDare(A, B, Q, R), std::runtime_error);
}

TEST(SolveDare, RejectsIndefiniteRAndBadSizes) {
  const Eigen::MatrixXd A = Eigen::MatrixXd::Identity(2, 2) * 0.5;
  const Eigen::MatrixXd B = Eigen::MatrixXd::Ones(2, 1);
  const Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(2, 2);
  EXPECT_THROW(solveDare(A, B, Q, -Eigen::MatrixXd::Identity(1, 1)), std::invalid_argument);
  EXPECT_THROW(solveDare(A, B, Eigen::MatrixXd::Identity(3, 3), Eigen::MatrixXd::Identity(1, 1)),
               std::invalid_argument);
}

// Kalman gains: the filter and predictor gains obey L = A M and A - L C is stable.
TEST(KalmanGains, PredictorIsAFilterGainTimesA) {
  const DiscreteModel d = paperPlant();
  const Eigen::RowVector4d C(0, 0, 1, 0);
  const Eigen::Matrix4d Qn = d.Bd * d.Bd.transpose() * 0.01 + Eigen::Matrix4d::Identity() * 1e-8;
  const Eigen::MatrixXd Rn = Eigen::MatrixXd::Identity(1, 1) * 1e-6;
  const KalmanResult k = kalmanGains(d.Ad, C, Qn, Rn);
  EXPECT_LT((k.L - d.Ad * k.M).norm(), 1e-12 * k.L.norm());
  EXPECT_LT(k.observer_poles.cwiseAbs().maxCoeff(), 1.0);
  Eigen::EigenSolver<Eigen::Matrix4d> es(d.Ad - k.L * C);
  ASSERT_EQ(es.info(), Eigen::Success);
  EXPECT_LT(es.eigenvalues().cwiseAbs().maxCoeff(), 1.0);
}

}  // namespace
}  // namespace flexarm
