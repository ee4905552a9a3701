#include "identification/identify_flexible_joint.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "rig_data.hpp"

namespace flexarm {
namespace {

using testing::expectParamsNear;
using testing::kT;
using testing::paperRig;
using testing::rigRecord;
using testing::scaled;

// Noise-free: the validation half is simulated exactly (fit 100 %), and the prediction errors
// there are zero to rounding.
TEST(IdentifyFlexibleJoint, NoiseFreeRecordValidatesPerfectly) {
  const IdentificationData record = rigRecord(paperRig(false), kT, 2000, PrbsSpec{1.0, 0.3, 3});
  const IdentificationResult r =
      identifyFlexibleJoint(record, scaled(FlexibleJointParams{}, 1.5), IdentificationOptions{});
  EXPECT_EQ(r.estimation_samples, 1000);
  EXPECT_EQ(r.validation_samples, 1000);
  EXPECT_NEAR(r.validation.fit_percent, 100.0, 1e-6);
  EXPECT_LT(r.validation_residuals.cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_NEAR(r.u_mean, record.u.mean(), 1e-15);
  ASSERT_EQ(r.bode.omega.size(), 200);
  EXPECT_DOUBLE_EQ(r.bode.omega(0), 0.5);
  EXPECT_NEAR(r.bode.omega(199), 3.14159265358979323846 / kT, 1e-9);
  EXPECT_EQ(r.whiteness.correlation.size(), 25);
  EXPECT_EQ(r.cross_correlation.correlation.size(), 26);
}

// The targets on the simulated rig with its default imperfections, 100 s of data,
// start 50 % off: Ja, k, f, ktau within 5 %, b within 25 %, validation fit >= 90 %, for the
// default experiment (paper.yaml: open loop, PRBS +-3 V, change probability 0.1) with either
// focus and for the closed-loop experiment (kp = 1 V/rad).
TEST(IdentifyFlexibleJoint, MeetsTheTargetsOnTheImperfectRig) {
  const FlexibleJointParams truth{};
  struct Case {
    const char* name;
    double kp;
    PemFocus focus;
  };
  for (const Case c : {Case{"open loop, prediction", 0.0, PemFocus::kPrediction},
                       Case{"open loop, simulation", 0.0, PemFocus::kSimulation},
                       Case{"closed loop, prediction", 1.0, PemFocus::kPrediction}}) {
    SCOPED_TRACE(c.name);
    const IdentificationData record =
        rigRecord(paperRig(true), kT, 6250, PrbsSpec{3.0, 0.1, 1}, c.kp);
    IdentificationOptions options;
    options.pem.focus = c.focus;
    const IdentificationResult r = identifyFlexibleJoint(record, scaled(truth, 1.5), options);
    EXPECT_TRUE(r.estimate.converged) << r.estimate.status;
    expectParamsNear(r.estimate.model.params, truth, 0.05, 0.25);
    EXPECT_GE(r.validation.fit_percent, 90.0);
    // The quantised encoder (step 2 pi / 4096 = 1.5 mrad) bounds the prediction error from
    // below: its rounding error alone has std 1.5e-3 / sqrt(12) = 4.4e-4 rad.
    EXPECT_GT(std::sqrt(r.estimate.noise_variance), 4e-4);
  }
}

}  // namespace
}  // namespace flexarm
