#include "ilc/trial_metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace flexarm {
namespace {

// Hand computation: r = [0, 1, 2, 3], y = [5, 1.5, 1, 3] -> e(1..3) = [-0.5, 1, 0]
// (sample 0 is not counted): max 1 at t = 2, rms = sqrt((0.25 + 1 + 0) / 3).
TEST(TrialErrors, HandComputedExample) {
  const Eigen::Vector4d r(0, 1, 2, 3), y(5, 1.5, 1, 3);
  const TrialErrors e = trialErrors(r, y);
  EXPECT_DOUBLE_EQ(e.max_abs, 1.0);
  EXPECT_EQ(e.argmax, 2);
  EXPECT_DOUBLE_EQ(e.rms, std::sqrt(1.25 / 3.0));
}

TEST(TrialErrors, BadInputGivesNaN) {
  EXPECT_TRUE(std::isnan(trialErrors(Eigen::Vector3d(0, 1, 2), Eigen::Vector2d(0, 1)).max_abs));
  EXPECT_TRUE(std::isnan(
      trialErrors(Eigen::Vector3d(0, 1, 2), Eigen::Vector3d(0, std::nan(""), 2)).rms));
}

}  // namespace
}  // namespace flexarm
