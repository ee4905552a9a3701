#include "model/discretize.hpp"

#include <gtest/gtest.h>

#include "model/flexible_joint.hpp"
#include "reference_data.hpp"

namespace flexarm {
namespace {

using test::matrixOf;
using test::referenceData;
using test::relativeError;
using test::vectorOf;

// Reference: paper_setup.json Ad, Bd from Octave c2d (which agrees with an independent expm to
// 6e-14). Tolerance 1e-9 relative, element by element.
TEST(C2dZoh, MatchesOctaveC2d) {
  const FlexibleJointModel m = flexibleJointModel(FlexibleJointParams{});
  const DiscreteModel d = c2dZoh(m.A, m.B, 0.016);
  EXPECT_LT(relativeError(d.Ad, matrixOf(referenceData()["Ad"])), 1e-9);
  EXPECT_LT(relativeError(d.Bd, vectorOf(referenceData()["Bd"])), 1e-9);
}

// Analytic case: a double integrator x'' = u has Ad = [[1, T], [0, 1]], Bd = [T^2/2, T].
TEST(C2dZoh, DoubleIntegratorAnalytic) {
  Eigen::Matrix2d A;
  A << 0, 1, 0, 0;
  const Eigen::Vector2d B(0, 1);
  const double T = 0.25;
  const DiscreteModel d = c2dZoh(A, B, T);
  EXPECT_NEAR(d.Ad(0, 1), T, 1e-15);
  EXPECT_NEAR(d.Ad(0, 0), 1.0, 1e-15);
  EXPECT_NEAR(d.Bd(0, 0), T * T / 2, 1e-15);
  EXPECT_NEAR(d.Bd(1, 0), T, 1e-15);
}

TEST(C2dZoh, RejectsBadSizesAndSampleTime) {
  EXPECT_THROW(c2dZoh(Eigen::MatrixXd::Zero(2, 3), Eigen::MatrixXd::Zero(2, 1), 0.1),
               std::invalid_argument);
  EXPECT_THROW(c2dZoh(Eigen::MatrixXd::Zero(2, 2), Eigen::MatrixXd::Zero(3, 1), 0.1),
               std::invalid_argument);
  EXPECT_THROW(c2dZoh(Eigen::MatrixXd::Zero(2, 2), Eigen::MatrixXd::Zero(2, 1), 0.0),
               std::invalid_argument);
}

}  // namespace
}  // namespace flexarm
