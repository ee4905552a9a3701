#include "control/lqg.hpp"

#include <gtest/gtest.h>

#include "reference_data.hpp"

namespace flexarm {
namespace {

using test::referenceData;
using test::relativeError;
using test::vectorOf;

// Reference: paper_setup.json "lqg" (Octave dlqr and dlqe/dare on the ZOH model with the
// process noise through the ZOH of [B, [0, 1/Ja, 0, 0]]). Tolerance 1e-9 relative per entry.
TEST(DesignLqg, MatchesOctaveDesign) {
  const LqgDesign d = designLqg(FlexibleJointParams{}, 0.016, LqgWeights{});
  const auto& ref = referenceData()["lqg"];
  EXPECT_LT(relativeError(d.K.transpose(), vectorOf(ref["K"])), 1e-9);
  EXPECT_LT(std::abs(d.Nbar - ref["Nbar"].get<double>()) / ref["Nbar"].get<double>(), 1e-9);
  EXPECT_LT(relativeError(d.L, vectorOf(ref["L_predictor"])), 1e-9);
  EXPECT_LT(relativeError(d.M, vectorOf(ref["M_filter"])), 1e-9);
}

// Controller and observer poles: Octave's eig of Ad - Bd K and Ad - L C, compared as sorted
// moduli (1e-9 relative).
TEST(DesignLqg, PolesMatchReference) {
  const LqgDesign d = designLqg(FlexibleJointParams{}, 0.016, LqgWeights{});
  const auto& ref = referenceData()["lqg"];
  auto moduli = [](const Eigen::VectorXd& re, const Eigen::VectorXd& im) {
    Eigen::VectorXd m = (re.array().square() + im.array().square()).sqrt();
    std::sort(m.data(), m.data() + m.size());
    return m;
  };
  Eigen::VectorXd got_c = d.controller_poles.cwiseAbs();
  std::sort(got_c.data(), got_c.data() + got_c.size());
  Eigen::VectorXd got_o = d.observer_poles.cwiseAbs();
  std::sort(got_o.data(), got_o.data() + got_o.size());
  EXPECT_LT(relativeError(got_c, moduli(vectorOf(ref["ctrl_poles_z_re"]),
                                        vectorOf(ref["ctrl_poles_z_im"]))), 1e-9);
  EXPECT_LT(relativeError(got_o, moduli(vectorOf(ref["obs_poles_z_re"]),
                                        vectorOf(ref["obs_poles_z_im"]))), 1e-9);
}

// Streaming law, checked by hand for two samples from xhat = 0:
// u(0) = Nbar r ref(0); xhat(1) = Ad*0 + Bd u(0) + L (theta_m(0) - 0).
TEST(LqgController, FollowsTheLawSampleBySample) {
  const LqgDesign d = designLqg(FlexibleJointParams{}, 0.016, LqgWeights{});
  LqgController c(d);
  const double ref0 = 0.2, th0 = 0.05, uilc0 = 0.7;
  const LqgController::Step s0 = c.step(th0, ref0, uilc0);
  ASSERT_TRUE(s0.ok);
  EXPECT_DOUBLE_EQ(s0.u_fb, d.Nbar * d.r * ref0);
  const Eigen::Vector4d x1 = d.Bd * s0.u_fb + d.L * th0;  // observer blind to the ILC input
  EXPECT_LT((c.stateEstimate() - x1).norm(), 1e-15 * x1.norm() + 1e-300);
  const LqgController::Step s1 = c.step(0.1, ref0, 0.0);
  EXPECT_NEAR(s1.u_fb, -d.K.dot(x1) + d.Nbar * d.r * ref0, 1e-12);
}

TEST(LqgController, ObserverSeesIlcWhenAsked) {
  LqgWeights w;
  w.observer_sees_ilc = true;
  const LqgDesign d = designLqg(FlexibleJointParams{}, 0.016, w);
  LqgController c(d);
  const LqgController::Step s0 = c.step(0.0, 0.0, 1.0);
  EXPECT_LT((c.stateEstimate() - d.Bd * (s0.u_fb + 1.0)).norm(), 1e-15);
}

TEST(LqgController, NonFiniteInputKeepsStateAndReportsIt) {
  const LqgDesign d = designLqg(FlexibleJointParams{}, 0.016, LqgWeights{});
  LqgController c(d);
  (void)c.step(0.1, 0.2, 0.0);
  const Eigen::Vector4d before = c.stateEstimate();
  const LqgController::Step s = c.step(std::nan(""), 0.2, 0.0);
  EXPECT_FALSE(s.ok);
  EXPECT_EQ(s.u_fb, 0.0);
  EXPECT_EQ(c.stateEstimate(), before);
}

TEST(DesignLqg, RejectsBadWeightsNamingThem) {
  LqgWeights w;
  w.R = 0.0;
  try {
    (void)designLqg(FlexibleJointParams{}, 0.016, w);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("R must be"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace flexarm
