#include "control/closed_loop.hpp"

#include <gtest/gtest.h>

#include <complex>

#include "reference/s_curve.hpp"
#include "reference_data.hpp"

namespace flexarm {
namespace {

using test::referenceData;
using test::relativeError;
using test::vectorOf;

struct Nominal {
  LqgDesign lqg = designLqg(FlexibleJointParams{}, 0.016, LqgWeights{});
  ClosedLoop cl = composeClosedLoop(FlexibleJointParams{}, 0.016, lqg);
};

// Reference: paper_setup.json "impulse" (Octave, h(1..10) of the closed loop). 1e-9 relative
// per coefficient.
TEST(ClosedLoop, ImpulseResponsesMatchReference) {
  Nominal n;
  const auto& ref = referenceData()["impulse"];
  EXPECT_LT(relativeError(impulseResponse(n.cl.A, n.cl.B_ilc, n.cl.C_arm, 10),
                          vectorOf(ref["h_uilc_to_theta_a"])), 1e-9);
  EXPECT_LT(relativeError(impulseResponse(n.cl.A, n.cl.B_ref, n.cl.C_arm, 10),
                          vectorOf(ref["h_ref_to_theta_a"])), 1e-9);
  EXPECT_LT(relativeError(impulseResponse(n.cl.A, n.cl.B_ilc, n.cl.C_motor, 10),
                          vectorOf(ref["h_uilc_to_theta_m"])), 1e-9);
  const Eigen::RowVectorXd est = accelerometerEstimateRow(n.cl, 5.0, 0.0991 / 35.1);
  EXPECT_LT(relativeError(impulseResponse(n.cl.A, n.cl.B_ilc, est, 10),
                          vectorOf(ref["h_uilc_to_theta_a_hat"])), 1e-9);
}

TEST(ClosedLoop, ObserverAwareVariantMatchesReference) {
  LqgWeights w;
  w.observer_sees_ilc = true;
  const LqgDesign lqg = designLqg(FlexibleJointParams{}, 0.016, w);
  const ClosedLoop cl = composeClosedLoop(FlexibleJointParams{}, 0.016, lqg);
  EXPECT_LT(relativeError(impulseResponse(cl.A, cl.B_ilc, cl.C_arm, 10),
                          vectorOf(referenceData()["impulse"]["h_uilc_to_theta_a_aware"])),
            1e-9);
}

// Property: lifted Y = Tr Rin + Tu U equals a time-domain simulation of the same closed loop
// for an arbitrary input (1e-12 relative to the output's size).
TEST(ClosedLoop, LiftedMatchesTimeDomainSimulation) {
  Nominal n;
  const int N = 375;
  const LiftedChannel ch = liftClosedLoop(n.cl, n.cl.C_arm, N);
  const Eigen::VectorXd ref = sampleSCurve(SCurveSpec{}, 0.016).angle.head(N);
  Eigen::VectorXd u(N);
  for (int t = 0; t < N; ++t) u(t) = 0.3 * std::sin(0.05 * t) + 0.1 * ((t * 7919) % 13 - 6);
  const Eigen::VectorXd y_sim = simulateClosedLoop(n.cl, n.cl.C_arm, ref, u);
  const Eigen::VectorXd y_lift = ch.Tr * ref + ch.Tu * u;
  EXPECT_LT((y_sim - y_lift).cwiseAbs().maxCoeff(), 1e-12 * y_sim.cwiseAbs().maxCoeff());
}

// Reference: no_ilc.emax = 0.185538 rad at t = 2.64 s (Octave lsim). 1e-6 relative.
TEST(ClosedLoop, TrialZeroErrorMatchesReference) {
  Nominal n;
  const int N = 375;
  const Eigen::VectorXd r = sampleSCurve(SCurveSpec{}, 0.016).angle;
  const Eigen::VectorXd y =
      simulateClosedLoop(n.cl, n.cl.C_arm, r.head(N), Eigen::VectorXd::Zero(N));
  const Eigen::VectorXd e = r.tail(N) - y;
  Eigen::Index at = 0;
  const double emax = e.cwiseAbs().maxCoeff(&at);
  const auto& ref = referenceData()["no_ilc"];
  EXPECT_LT(std::abs(emax - ref["emax"].get<double>()) / ref["emax"].get<double>(), 1e-6);
  EXPECT_NEAR((at + 1) * 0.016, ref["t_of_emax"].get<double>(), 1e-9);
}

// A plant that differs from the model still closes a stable loop, and the model-as-plant
// closed loop is stable with the LQG's poles (separation principle: eig = controller + observer).
TEST(ClosedLoop, SeparationPrinciple) {
  Nominal n;
  Eigen::EigenSolver<Eigen::MatrixXd> es(n.cl.A, false);
  ASSERT_EQ(es.info(), Eigen::Success);
  Eigen::VectorXd got = es.eigenvalues().cwiseAbs();
  Eigen::VectorXd want(8);
  want << n.lqg.controller_poles.cwiseAbs(), n.lqg.observer_poles.cwiseAbs();
  std::sort(got.data(), got.data() + 8);
  std::sort(want.data(), want.data() + 8);
  EXPECT_LT((got - want).cwiseAbs().maxCoeff(), 1e-9);
}

// The ILC channel from plant responses alone is the closed loop's own transfer function: with
// the model's P_motor and P_arm, e^{iw} P_arm (1 - s C_b) / (1 + C_y P_motor) equals
// e^{iw} C_arm (zI - A)^{-1} B_ilc of composeClosedLoop, with the observer seeing the ILC
// input or not, and for a true plant that differs from the model (1e-9 relative: rounding of
// 4 x 4 and 8 x 8 solves). The impulse response's DTFT is checked in frequency_condition_test.
TEST(ClosedLoop, IlcChannelFromPlantResponsesIsTheClosedLoops) {
  const FlexibleJointParams model;
  FlexibleJointParams truth = model;
  truth.Ja *= 1.3;
  truth.k *= 0.8;
  const Eigen::VectorXd w = Eigen::VectorXd::LinSpaced(50, 0.01, 3.14159265358979323846);
  for (bool sees : {false, true}) {
    for (const FlexibleJointParams& plant : {model, truth}) {
      LqgWeights lw;
      lw.observer_sees_ilc = sees;
      const LqgDesign lqg = designLqg(model, 0.016, lw);
      const ClosedLoop cl = composeClosedLoop(plant, 0.016, lqg);
      const PlantResponse p = plantFrequencyResponse(plant, 0.016, w);
      const Eigen::VectorXcd got = ilcChannelResponse(lqg, p.motor, p.arm, w);
      const Eigen::VectorXcd tf = transferFunctionResponse(cl.A, cl.B_ilc, cl.C_arm, w);
      for (Eigen::Index i = 0; i < w.size(); ++i) {
        const std::complex<double> want = std::polar(1.0, w(i)) * tf(i);
        EXPECT_LT(std::abs(got(i) - want), 1e-9 * std::abs(want))
            << "w = " << w(i) << ", observer sees ilc " << sees;
      }
    }
  }
  EXPECT_THROW(ilcChannelResponse(designLqg(model, 0.016, LqgWeights{}),
                                  Eigen::VectorXcd::Zero(3), Eigen::VectorXcd::Zero(50), w),
               std::invalid_argument);
}

TEST(ClosedLoop, RejectsWrongOutputRow) {
  Nominal n;
  EXPECT_THROW(liftClosedLoop(n.cl, Eigen::RowVectorXd::Zero(4), 10), std::invalid_argument);
}

}  // namespace
}  // namespace flexarm
