#include "ilc/gradient_ilc.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <string>

#include "config/experiment_config.hpp"
#include "config/experiment_design.hpp"
#include "control/closed_loop.hpp"
#include "random_vector.hpp"

namespace flexarm {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// The report's closed loop (deploy/config defaults, T = 0.016 s) over a trial of N samples,
// with its lifted Tu formed here for the dense references.
struct Loop {
  ExperimentDesign d;
  MatrixXd Tu;
};

Loop paperLoop(double duration) {
  ExperimentConfig cfg;
  cfg.reference.duration = duration;
  cfg.reference.accel_time = std::min(2.0, (duration - cfg.reference.rest_before) / 2.0 - 0.25);
  Loop l{designExperiment(cfg), MatrixXd()};
  l.Tu = liftClosedLoop(l.d.closed_loop, l.d.closed_loop.C_arm, l.d.N).Tu;
  return l;
}

// Weights that vary per sample, so that a misplaced We or Wu shows.
IlcWeights variedWeights(int N) {
  IlcWeights w;
  w.we = VectorXd::LinSpaced(N, 0.5, 2.0);
  w.wu = VectorXd::LinSpaced(N, 1e-3, 1e-2);
  return w;
}

// The update, its adjoint and lambda_max(H) against the dense formulas of the header with the
// lifted Tu: U + beta (Tu^T We E - Wu U), Q = I - beta Wu, R = beta Tu^T We, H = Tu^T We Tu + Wu.
TEST(GradientIlc, UpdateAdjointAndStepAreTheDenseFormulas) {
  const Loop l = paperLoop(4.0);  // N = 250
  const int N = l.d.N;
  const IlcWeights w = variedWeights(N);
  const GradientIlc ilc(l.d.armChannel(), w, GradientIlcSettings{});
  ASSERT_EQ(ilc.samples(), N);

  const MatrixXd H = l.Tu.transpose() * w.we.asDiagonal() * l.Tu + MatrixXd(w.wu.asDiagonal());
  Eigen::SelfAdjointEigenSolver<MatrixXd> eig(H, Eigen::EigenvaluesOnly);
  ASSERT_EQ(eig.info(), Eigen::Success);
  const double lambda_max = eig.eigenvalues().maxCoeff();
  // Tolerance: the Arnoldi estimate converges to lambda_max from below; 1e-6 relative is far
  // looser than its stopping rule (1e-9) and far tighter than any error that matters here.
  EXPECT_NEAR(ilc.hessianNorm(), lambda_max, 1e-6 * lambda_max);
  EXPECT_LE(ilc.hessianNorm(), lambda_max * (1.0 + 1e-12));
  EXPECT_DOUBLE_EQ(ilc.step(), 1.0 / ilc.hessianNorm());
  EXPECT_DOUBLE_EQ(ilc.monotoneBound(), 2.0 / ilc.hessianNorm());

  const double beta = ilc.step();
  const VectorXd U = randomVector(N, 1), E = randomVector(N, 2), y = randomVector(N, 3);
  const VectorXd want =
      U + beta * (l.Tu.transpose() * w.we.asDiagonal() * E - w.wu.asDiagonal() * U);
  // Tolerance: rounding of O(N) recursions against dense products of norm ~1.
  EXPECT_LT((ilc.update(U, E) - want).norm(), 1e-11 * want.norm());
  VectorXd qt, rt;
  ilc.updateAdjoint(y, qt, rt);
  EXPECT_LT((qt - (y - beta * w.wu.asDiagonal() * y)).norm(), 1e-12 * y.norm());
  EXPECT_LT((rt - beta * w.we.asDiagonal() * l.Tu * y).norm(), 1e-11 * y.norm());

  // rho of the settings replaces the weights' Wu: 0 drops the input term.
  GradientIlcSettings no_input;
  no_input.rho = 0.0;
  const GradientIlc g0(l.d.armChannel(), w, no_input);
  const VectorXd want0 = U + g0.step() * (l.Tu.transpose() * w.we.asDiagonal() * E);
  EXPECT_LT((g0.update(U, E) - want0).norm(), 1e-11 * want0.norm());

  // A given step is used as it is.
  GradientIlcSettings s;
  s.step = 0.25 * beta;
  EXPECT_DOUBLE_EQ(GradientIlc(l.d.armChannel(), w, s).step(), 0.25 * beta);
}

// With the model as the plant the automatic step converges monotonically: J (eq. 16 without
// the step term) falls every trial, and with Wu = 0 so does ||E||. A step past 2 / lambda_max
// diverges: the matrix-free analysis sees a spectral radius above 1.
TEST(GradientIlc, AutomaticStepConvergesMonotonicallyAndTwiceTheBoundDiverges) {
  const Loop l = paperLoop(6.0);  // N = 375, the report's trial
  const int N = l.d.N;
  IlcWeights w;
  w.rho = 0.0;
  const GradientIlc ilc(l.d.armChannel(), w, GradientIlcSettings{});
  const VectorXd e0 = l.d.ref_out - l.d.armChannel().applyTr(l.d.ref_in);
  VectorXd U = VectorXd::Zero(N);
  double last = e0.norm();
  for (int k = 0; k < 30; ++k) {
    const VectorXd E = e0 - l.Tu * U;
    EXPECT_LE(E.norm(), last * (1.0 + 1e-12)) << "trial " << k;
    last = E.norm();
    U = ilc.update(U, E);
  }
  EXPECT_LT(last, 0.5 * e0.norm());

  const IlcPrediction good =
      predictIlcMatrixFree(ilc, l.d.armChannel(), l.d.armChannel(), l.d.ref_in, l.d.ref_out, 5);
  EXPECT_LT(good.spectral_radius, 1.0);
  GradientIlcSettings s;
  s.step = 2.0 * ilc.monotoneBound();
  const GradientIlc too_far(l.d.armChannel(), w, s);
  const IlcPrediction bad =
      predictIlcMatrixFree(too_far, l.d.armChannel(), l.d.armChannel(), l.d.ref_in, l.d.ref_out, 5);
  EXPECT_GT(bad.spectral_radius, 1.0);
}

TEST(GradientIlc, WrongLengthsGiveEmptyResults) {
  const Loop l = paperLoop(4.0);
  const int N = l.d.N;
  const GradientIlc ilc(l.d.armChannel(), IlcWeights{}, GradientIlcSettings{});
  EXPECT_EQ(ilc.update(VectorXd::Zero(N - 1), VectorXd::Zero(N)).size(), 0);
  EXPECT_EQ(ilc.update(VectorXd::Zero(N), VectorXd::Zero(N + 1)).size(), 0);
  VectorXd qt = VectorXd::Ones(3), rt = VectorXd::Ones(3);
  ilc.updateAdjoint(VectorXd::Zero(N + 2), qt, rt);
  EXPECT_EQ(qt.size(), 0);
  EXPECT_EQ(rt.size(), 0);
  EXPECT_GT(ilc.memoryBytes(), 0u);
}

TEST(GradientIlc, RefusesBadSettingsNamingTheValue) {
  const Loop l = paperLoop(4.0);
  const int N = l.d.N;
  const auto message = [&](const IlcWeights& w, double step) {
    try {
      GradientIlc ilc(l.d.armChannel(), w, GradientIlcSettings{step});
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  EXPECT_NE(message(IlcWeights{}, -0.5).find("step must be finite and >= 0"), std::string::npos);
  EXPECT_NE(message(IlcWeights{}, -0.5).find("-0.5"), std::string::npos);
  IlcWeights w;
  w.we = VectorXd::Ones(N - 1);
  EXPECT_NE(message(w, 0.0).find("we has " + std::to_string(N - 1) + " entries"),
            std::string::npos);
  w = IlcWeights{};
  w.wu = -VectorXd::Ones(N);
  EXPECT_NE(message(w, 0.0).find("wu must be finite and >= 0"), std::string::npos);
  w = IlcWeights{};
  w.we = VectorXd::Zero(N);
  w.rho = 0.0;
  EXPECT_NE(message(w, 0.0).find("lambda_max"), std::string::npos);
}

}  // namespace
}  // namespace flexarm
