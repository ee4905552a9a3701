#include "reference/s_curve.hpp"

#include <gtest/gtest.h>

#include "reference_data.hpp"

namespace flexarm {
namespace {

using test::referenceData;
using test::vectorOf;

// Reference: paper_setup.json "reference" (376 samples, first 40 listed, their sum), 1e-12.
TEST(SCurve, MatchesReferenceSamples) {
  const SCurve s = sampleSCurve(SCurveSpec{}, 0.016);
  const auto& ref = referenceData()["reference"];
  ASSERT_EQ(s.angle.size(), ref["samples"].get<int>());
  const Eigen::VectorXd first = vectorOf(ref["r_first_40"]);
  EXPECT_LT((s.angle.head(40) - first).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(s.angle.sum(), ref["r_sum"].get<double>(), 1e-10);
  EXPECT_NEAR(s.a, ref["a_rad_s2"].get<double>(), 1e-15);
}

// Shape: 0 before rest_before, final_angle after the motion, monotone, velocity peak a * t_acc.
TEST(SCurve, ShapeAndPeakVelocity) {
  const SCurveSpec spec;
  const SCurve s = sampleSCurve(spec, 0.016);
  EXPECT_EQ(s.angle(0), 0.0);
  EXPECT_DOUBLE_EQ(s.angle(s.angle.size() - 1), spec.final_angle);
  for (Eigen::Index k = 1; k < s.angle.size(); ++k) EXPECT_GE(s.angle(k), s.angle(k - 1));
  EXPECT_LE(s.velocity.maxCoeff(), s.a * spec.accel_time + 1e-12);
  EXPECT_NEAR(sCurveAngle(spec, spec.rest_before + spec.accel_time), spec.final_angle / 2, 1e-15);
}

TEST(SCurve, NegativeFinalAngleMirrors) {
  SCurveSpec neg;
  neg.final_angle = -1.5;
  const SCurve a = sampleSCurve(SCurveSpec{}, 0.016);
  const SCurve b = sampleSCurve(neg, 0.016);
  EXPECT_LT((a.angle + b.angle).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(SCurve, SampleTimeMustDivideDuration) {
  try {
    (void)sampleSCurve(SCurveSpec{}, 0.007);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("does not divide"), std::string::npos) << e.what();
  }
  EXPECT_EQ(trialSamples(6.0, 0.016), 375);
}

TEST(SCurve, MotionMustFitTheTrial) {
  SCurveSpec s;
  s.duration = 4.0;  // 0.5 + 2 * 2 > 4
  EXPECT_THROW(s.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace flexarm
