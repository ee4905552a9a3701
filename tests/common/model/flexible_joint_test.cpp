#include "model/flexible_joint.hpp"

#include <gtest/gtest.h>

#include "reference_data.hpp"

namespace flexarm {
namespace {

using test::matrixOf;
using test::referenceData;
using test::relativeError;
using test::vectorOf;

// Reference: paper_setup.json A_cont / B_cont (Octave). Same formula, so 1e-14 relative.
TEST(FlexibleJointModel, MatchesReferenceContinuousModel) {
  const FlexibleJointModel m = flexibleJointModel(FlexibleJointParams{});
  EXPECT_LT(relativeError(m.A, matrixOf(referenceData()["A_cont"])), 1e-14);
  EXPECT_LT(relativeError(m.B, vectorOf(referenceData()["B_cont"])), 1e-14);
  EXPECT_EQ(m.C_motor, Eigen::RowVector4d(0, 0, 1, 0));
  EXPECT_EQ(m.C_arm, Eigen::RowVector4d(1, 0, 0, 0));
}

// The spring acts on theta_m/r - theta_a: a pure rotation theta_a = c, theta_m = r c produces
// no acceleration (rigid-body mode, the pole at 0).
TEST(FlexibleJointModel, RigidBodyRotationIsAnEquilibrium) {
  const FlexibleJointModel m = flexibleJointModel(FlexibleJointParams{});
  const Eigen::Vector4d x(0.3, 0.0, 0.3 * 5.0, 0.0);
  EXPECT_NEAR((m.A * x).norm(), 0.0, 1e-12);
}

// The accelerometer output is the arm-rate row of A.
TEST(FlexibleJointModel, ArmAccelerationRow) {
  const FlexibleJointModel m = flexibleJointModel(FlexibleJointParams{});
  const Eigen::Vector4d x(0.1, -0.2, 0.7, 1.1);
  EXPECT_DOUBLE_EQ(m.C_arm_acc.dot(x), (m.A * x)(1));
}

TEST(FlexibleJointModel, RejectsNonPositiveParameterNamingIt) {
  FlexibleJointParams p;
  p.k = -1.0;
  try {
    (void)flexibleJointModel(p);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("k must be"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("-1"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace flexarm
