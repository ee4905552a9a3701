#include "config/experiment_design.hpp"

#include <gtest/gtest.h>

#include "ilc/gradient_ilc.hpp"
#include "ilc/heuristic_ilc.hpp"
#include "ilc/riccati_ilc.hpp"

namespace flexarm {
namespace {

using Eigen::VectorXd;

// A 60 s trial at 1 kHz: N = 60000. The default (riccati) design forms no N x N matrix and
// holds O(N) memory: (8 + 1 + 2) doubles per sample for the recursion and the weights.
TEST(ExperimentDesign, LongTrialIsDesignedWithoutLiftedMatrices) {
  ExperimentConfig cfg;
  cfg.sample_time = 0.001;
  cfg.reference.duration = 60.0;
  const ExperimentDesign d = designExperiment(cfg);
  EXPECT_EQ(d.N, 60000);
  EXPECT_FALSE(d.lifted);
  EXPECT_EQ(d.arm.Tu.size(), 0);
  EXPECT_EQ(d.arm_estimate.Tu.size(), 0);
  EXPECT_EQ(d.ilc, nullptr);
  ASSERT_NE(d.updater, nullptr);
  EXPECT_EQ(d.updater->samples(), 60000);
  EXPECT_NE(dynamic_cast<const RiccatiIlc*>(d.updater.get()), nullptr);
  EXPECT_EQ(d.updater->memoryBytes(), 60000u * 11u * sizeof(double));
  // The first update from U = 0 is finite and of length N.
  const VectorXd E0 = d.ref_out - d.armChannel().applyTr(d.ref_in);
  const VectorXd U1 = d.updater->update(VectorXd::Zero(d.N), E0);
  ASSERT_EQ(U1.size(), d.N);
  EXPECT_TRUE(U1.allFinite());
}

// The lifted matrices are refused for N = 60000 (29 GB each) before anything is allocated.
TEST(ExperimentDesign, LiftedMatricesAreRefusedForALongTrial) {
  ExperimentConfig cfg;
  cfg.sample_time = 0.001;
  cfg.reference.duration = 60.0;
  EXPECT_THROW(designExperiment(cfg, DesignOptions{/*lifted=*/true}), std::invalid_argument);
  cfg.ilc.solver = IlcSolver::kLifted;
  try {
    (void)designExperiment(cfg);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("N = 60000"), std::string::npos) << e.what();
  }
}

TEST(ExperimentDesign, LiftedSolverIsTheLiftedIlc) {
  ExperimentConfig cfg;
  cfg.ilc.solver = IlcSolver::kLifted;
  const ExperimentDesign d = designExperiment(cfg);
  EXPECT_TRUE(d.lifted);
  EXPECT_EQ(d.arm.Tu.rows(), 375);
  EXPECT_EQ(d.updater.get(), d.ilc.get());
}

// ilc.law: heuristic makes the updater a HeuristicIlc of the configured settings (ilc.solver
// is the norm-optimal law's and changes nothing), and the prediction, lifted analysis asked
// or not, is the matrix-free one of that updater: the same numbers both ways.
TEST(ExperimentDesign, HeuristicLawIsTheUpdaterAndItsPrediction) {
  ExperimentConfig cfg;
  cfg.ilc.law = IlcLaw::kHeuristic;
  cfg.ilc.solver = IlcSolver::kLifted;
  const ExperimentDesign d = designExperiment(cfg);
  EXPECT_EQ(d.law, IlcLaw::kHeuristic);
  EXPECT_FALSE(d.lifted);
  const auto* h = dynamic_cast<const HeuristicIlc*>(d.updater.get());
  ASSERT_NE(h, nullptr);
  EXPECT_EQ(h->samples(), 375);
  EXPECT_EQ(h->settings().lead, cfg.ilc.heuristic.lead);
  const IlcPrediction p = predictNominal(d, 5, /*learn_on_estimate=*/false);
  const ExperimentDesign dl = designExperiment(cfg, DesignOptions{/*lifted=*/true});
  EXPECT_TRUE(dl.lifted);
  const IlcPrediction pl = predictNominal(dl, 5, false);
  for (int k = 0; k <= 5; ++k) EXPECT_DOUBLE_EQ(pl.max_error(k), p.max_error(k)) << k;
  // The defaults learn on the report's rig: below 2 % of trial 0 after 5 trials (predicted
  // 0.46 % with the estimate, docs/ilc-update.md).
  EXPECT_LT(p.max_error(5), 0.02 * p.max_error(0));
  // No lead and a high gain: the law diverges, and the analysis says so.
  cfg.ilc.heuristic.lead = 0;
  cfg.ilc.heuristic.gain = 20.0;
  const IlcPrediction bad = predictNominal(designExperiment(cfg), 5, false);
  EXPECT_GT(bad.spectral_radius, 1.0);
}

// ilc.law: gradient makes the updater a GradientIlc on the design model's arm channel with the
// config's weights; its prediction is the matrix-free one, the same with the lifted analysis.
// On the report's rig it learns about as the norm-optimal law does (predicted 4.1 % of trial
// 0 after 5 trials, docs/ilc-update.md), and a step past the monotone bound diverges.
TEST(ExperimentDesign, GradientLawIsTheUpdaterAndItsPrediction) {
  ExperimentConfig cfg;
  cfg.ilc.law = IlcLaw::kGradient;
  const ExperimentDesign d = designExperiment(cfg);
  const auto* g = dynamic_cast<const GradientIlc*>(d.updater.get());
  ASSERT_NE(g, nullptr);
  EXPECT_EQ(g->samples(), 375);
  EXPECT_DOUBLE_EQ(g->step(), 1.0 / g->hessianNorm());
  const IlcPrediction p = predictNominal(d, 5, false);
  const IlcPrediction pl = predictNominal(designExperiment(cfg, DesignOptions{true}), 5, false);
  for (int k = 0; k <= 5; ++k) EXPECT_DOUBLE_EQ(pl.max_error(k), p.max_error(k)) << k;
  EXPECT_LT(p.spectral_radius, 1.0);
  EXPECT_LT(p.max_error(5), 0.05 * p.max_error(0));
  cfg.ilc.gradient.step = 1.5 * g->monotoneBound();
  EXPECT_GT(predictNominal(designExperiment(cfg), 5, false).spectral_radius, 1.0);

  // Without the input term (ilc.gradient.rho: 0) the law minimises ||E|| alone: on the model
  // it goes far below the report's 4 %. Reference: 0.17 % of max|e_0| after 20 trials for
  // beta = 1 / sigma_max(Tu)^2, computed independently (issue 16); asserted 0.15 .. 0.19 %.
  cfg.ilc.gradient = GradientIlcSettings{};
  cfg.ilc.gradient.rho = 0.0;
  const IlcPrediction free = predictNominal(designExperiment(cfg), 20, false);
  EXPECT_GT(free.max_error(20), 0.0015 * free.max_error(0));
  EXPECT_LT(free.max_error(20), 0.0019 * free.max_error(0));
}

// windowWeights: samples at (first + i) T; [from, to) with the last sample included when `to`
// reaches it; 0 outside every window; the fallback when there is no window.
TEST(ExperimentDesign, WindowWeightsFollowTrialTime) {
  const double T = 0.5;  // samples at 0.5, 1.0, .. 3.0 (first = 1, N = 6)
  const std::vector<WeightWindow> w = {{0.0, 1.0, 2.0}, {2.0, 3.0, 5.0}};
  const VectorXd got = windowWeights(w, 6, T, 1, 1.0);
  VectorXd want(6);
  want << 2.0, 0.0, 0.0, 5.0, 5.0, 5.0;  // t = 0.5 | 1.0, 1.5 | 2.0, 2.5, 3.0 (= to, last)
  EXPECT_EQ(got, want);
  EXPECT_EQ(windowWeights({}, 4, T, 0, 0.25), VectorXd::Constant(4, 0.25));
  // Inputs u(0 .. 5) at 0, 0.5, .. 2.5: 3.0 is not a sample, the window ends at 2.5 (last).
  VectorXd want_u(6);
  want_u << 2.0, 2.0, 0.0, 0.0, 5.0, 5.0;
  EXPECT_EQ(windowWeights(w, 6, T, 0, 1.0), want_u);
}

// Config windows reach the updater: weighting only the first half of the trial's error leaves
// the update unchanged by errors in the second half.
TEST(ExperimentDesign, ErrorWindowMasksTheRestOfTheTrial) {
  ExperimentConfig cfg;
  cfg.ilc.we = {{0.0, 3.0, 1.0}};
  const ExperimentDesign d = designExperiment(cfg);
  ASSERT_EQ(d.weights.we.size(), d.N);
  EXPECT_EQ(d.weights.we.head(187).minCoeff(), 1.0);  // e(1) .. e(187) at <= 2.992 s
  EXPECT_EQ(d.weights.we.tail(d.N - 187).maxCoeff(), 0.0);
  VectorXd E = VectorXd::Zero(d.N);
  E.head(100).setConstant(0.01);
  VectorXd E2 = E;
  E2.tail(100).setConstant(1.0);  // errors where We = 0
  const VectorXd U = VectorXd::Zero(d.N);
  EXPECT_LT((d.updater->update(U, E) - d.updater->update(U, E2)).norm(),
            1e-12 * d.updater->update(U, E).norm());
}

}  // namespace
}  // namespace flexarm
