#include "ilc/frequency_condition.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "config/experiment_config.hpp"
#include "config/experiment_design.hpp"
#include "control/closed_loop.hpp"
#include "ilc/gradient_ilc.hpp"
#include "ilc/matrix_free_analysis.hpp"

namespace flexarm {

namespace {

using Eigen::VectorXcd;
using Eigen::VectorXd;

constexpr double kPi = 3.14159265358979323846;

ExperimentDesign paperDesign(double duration = 6.0) {
  ExperimentConfig cfg;
  cfg.reference.duration = duration;
  return designExperiment(cfg);
}

// G(w) is the DTFT of the impulse response h(1), h(2), .. with the lifted alignment:
// sum_j h(j) e^{-iw(j-1)}. The report's closed loop decays to below 1e-12 within 3000 samples
// (its slowest pole has |z| about 0.97), so the truncated sum is the reference (1e-9).
TEST(FrequencyCondition, ResponseIsTheTransformOfTheImpulseResponse) {
  const ExperimentDesign d = paperDesign();
  const ClosedLoop& cl = d.closed_loop;
  const int M = 3000;
  const VectorXd h = impulseResponse(cl.A, cl.B_ilc, cl.C_arm, M);
  ASSERT_LT(h.tail(100).cwiseAbs().maxCoeff(), 1e-12 * h.cwiseAbs().maxCoeff());
  const VectorXd w = VectorXd::LinSpaced(7, 0.01, kPi);
  const VectorXcd G = liftedFrequencyResponse(cl.A, cl.B_ilc, cl.C_arm, w);
  for (Eigen::Index i = 0; i < w.size(); ++i) {
    std::complex<double> want = 0.0;
    for (int j = 0; j < M; ++j) want += h(j) * std::polar(1.0, -w(i) * j);
    EXPECT_LT(std::abs(G(i) - want), 1e-9 * std::abs(want)) << "w = " << w(i);
  }
  EXPECT_THROW(liftedFrequencyResponse(cl.A, cl.B_ilc.head(3), cl.C_arm, w), std::invalid_argument);
  // An integrator has its pole on the unit circle: G is infinite at w = 0.
  Eigen::MatrixXd A1(1, 1);
  A1 << 1.0;
  try {
    (void)liftedFrequencyResponse(A1, VectorXd::Ones(1), Eigen::RowVectorXd::Ones(1),
                                  VectorXd::Zero(1));
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("singular at w = 0"), std::string::npos) << e.what();
  }
}

// Each law's Q and R against its lifted update, for a trial much longer than the impulse
// response (30 s, N = 1875). Reference: the lifted 2-norm of the iteration operator Q - R Tu
// of the updater the learner runs (Krylov estimate, matrix_free_analysis.hpp). Measured:
// norm_optimal 0.909090 against max |Q - R G| 0.909091, gradient 0.967107 against 0.967108;
// asserted within 1e-3 above and 3 % below. The heuristic law's lifted norm is larger, 0.823
// against 0.760: its last delta inputs learn nothing (S_delta drops the error past the end)
// and its filter starts from rest, ends that the frequency view leaves out; for it only the
// bound from below is asserted.
TEST(FrequencyCondition, LongTrialNormOfEachLawApproachesTheFrequencyBound) {
  ExperimentConfig cfg;
  cfg.reference.duration = 30.0;
  const VectorXd w = VectorXd::LinSpaced(2000, 1e-4, kPi);
  for (IlcLaw law : {IlcLaw::kNormOptimal, IlcLaw::kHeuristic, IlcLaw::kGradient}) {
    SCOPED_TRACE(ilcLawName(law));
    cfg.ilc.law = law;
    const ExperimentDesign d = designExperiment(cfg);
    const ClosedLoop& cl = d.closed_loop;
    const VectorXcd G = liftedFrequencyResponse(cl.A, cl.B_ilc, cl.C_arm, w);
    LawFrequencyResponse f;
    if (law == IlcLaw::kNormOptimal) {
      f = normOptimalFrequencyResponse(G, cfg.ilc.lambda, cfg.ilc.rho);
    } else if (law == IlcLaw::kHeuristic) {
      f = heuristicFrequencyResponse(cfg.ilc.heuristic, cfg.sample_time, w);
    } else {
      const auto& g = dynamic_cast<const GradientIlc&>(*d.updater);
      f = gradientFrequencyResponse(G, g.step(), cfg.ilc.rho);
    }
    const ConvergenceCondition c = convergenceCondition(f, G);
    EXPECT_TRUE(c.holds()) << c.max_factor;
    MatrixFreeOptions o;
    o.spectral_radius = false;
    o.krylov.dimension = 40;
    o.krylov.max_restarts = 10;
    const TrialChannel arm = d.armChannel();
    const IlcPrediction p = predictIlcMatrixFree(*d.updater, arm, arm, d.ref_in, d.ref_out, 0, o);
    std::printf("%s: lifted ||Q - R Tu||_2 %.6f, max |Q - R G| %.6f\n", ilcLawName(law), p.norm2,
                c.max_factor);
    EXPECT_GT(p.norm2, 0.97 * c.max_factor);
    if (law != IlcLaw::kHeuristic) {
      EXPECT_LE(p.norm2, c.max_factor + 1e-3);
    }
  }
}

// The closed forms: with the model as the plant the norm-optimal factor is
// lambda / (rho + lambda + |G|^2) < 1 everywhere; the heuristic law without lead and with a
// high gain violates the condition (the design test's divergent case), and with its default
// lead it holds.
TEST(FrequencyCondition, ClosedFormsAndTheHeuristicLead) {
  const ExperimentDesign d = paperDesign();
  const ClosedLoop& cl = d.closed_loop;
  const VectorXd w = VectorXd::LinSpaced(500, 1e-3, kPi);
  const VectorXcd G = liftedFrequencyResponse(cl.A, cl.B_ilc, cl.C_arm, w);
  const double lambda = 0.0023713737, rho = 0.00023713737;
  const ConvergenceCondition n =
      convergenceCondition(normOptimalFrequencyResponse(G, lambda, rho), G);
  for (Eigen::Index i = 0; i < w.size(); ++i)
    EXPECT_NEAR(n.factor(i), lambda / (rho + lambda + std::norm(G(i))), 1e-15);
  const ConvergenceCondition g = convergenceCondition(gradientFrequencyResponse(G, 100.0, rho), G);
  for (Eigen::Index i = 0; i < w.size(); ++i)
    EXPECT_NEAR(g.factor(i), std::abs(1.0 - 100.0 * (rho + std::norm(G(i)))), 1e-12);

  HeuristicIlcSettings h;
  EXPECT_TRUE(convergenceCondition(heuristicFrequencyResponse(h, 0.016, w), G).holds());
  h.lead = 0;
  h.gain = 20.0;
  const ConvergenceCondition bad = convergenceCondition(heuristicFrequencyResponse(h, 0.016, w), G);
  EXPECT_FALSE(bad.holds());
  EXPECT_LT(bad.margin(), 0.0);

  EXPECT_THROW(normOptimalFrequencyResponse(G, 0.0, rho), std::invalid_argument);
  EXPECT_THROW(gradientFrequencyResponse(G, -1.0, rho), std::invalid_argument);
  EXPECT_THROW(convergenceCondition(normOptimalFrequencyResponse(G, lambda, rho), G.head(3)),
               std::invalid_argument);
}

}  // namespace
}  // namespace flexarm
