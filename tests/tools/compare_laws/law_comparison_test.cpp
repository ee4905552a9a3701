#include "compare_laws/law_comparison.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "config/experiment_design.hpp"
#include "study/estimator_study.hpp"

namespace flexarm::compare {
namespace {

Eigen::VectorXd v(std::initializer_list<double> x) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(x.size()));
  Eigen::Index i = 0;
  for (double d : x) out(i++) = d;
  return out;
}

// The definitions of the header, case by case.
TEST(JudgeConvergence, FollowsItsDefinitions) {
  const Eigen::VectorXd rms = Eigen::VectorXd::Ones(6);
  // Settles at 0.05: within 10 % of the final value from k = 3 on.
  Convergence c = judgeConvergence(v({1.0, 0.3, 0.1, 0.054, 0.05, 0.05}), rms);
  EXPECT_TRUE(c.converged);
  EXPECT_EQ(c.iterations_to_converge, 3);
  EXPECT_DOUBLE_EQ(c.final_ratio, 0.05);
  // At a noise floor that wanders by 20 %: converged, within 10 % only from the last trial.
  c = judgeConvergence(v({1.0, 0.1, 0.02, 0.024, 0.02, 0.023}), rms);
  EXPECT_TRUE(c.converged);
  EXPECT_EQ(c.iterations_to_converge, 5);
  // Went back up to more than twice its best: not converged, though below trial 0.
  c = judgeConvergence(v({1.0, 0.1, 0.02, 0.05, 0.2, 0.5}), rms);
  EXPECT_FALSE(c.converged);
  EXPECT_EQ(c.iterations_to_converge, -1);
  // Grew: not converged.
  EXPECT_FALSE(judgeConvergence(v({1.0, 2.0, 4.0, 8.0, 16.0, 32.0}), rms).converged);
  // Not finite, no learning trial: not converged.
  EXPECT_FALSE(
      judgeConvergence(v({1.0, std::numeric_limits<double>::infinity()}), Eigen::VectorXd::Ones(2))
          .converged);
  EXPECT_FALSE(judgeConvergence(v({1.0}), Eigen::VectorXd::Ones(1)).converged);
  EXPECT_THROW(judgeConvergence(v({1.0, 0.5}), rms), std::invalid_argument);
}

// The design model scaled, the rig not; a bad scale is refused naming it.
TEST(LawComparison, ScalingTouchesTheDesignModelOnly) {
  ExperimentConfig cfg;
  const ExperimentConfig s = withDesignModelScaled(cfg, 0.5);
  EXPECT_DOUBLE_EQ(s.model.Ja, 0.5 * cfg.model.Ja);
  EXPECT_DOUBLE_EQ(s.model.k, 0.5 * cfg.model.k);
  EXPECT_DOUBLE_EQ(s.model.b, cfg.model.b);
  EXPECT_DOUBLE_EQ(s.simulator.plant.Ja, cfg.simulator.plant.Ja);
  EXPECT_DOUBLE_EQ(s.simulator.plant.k, cfg.simulator.plant.k);
  try {
    (void)withDesignModelScaled(cfg, -1.0);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("got -1"), std::string::npos) << e.what();
  }
}

// A law's nominal case is the estimator study's experiment of that law (the same simulator,
// noise and update), so the numbers are the study's to the last bit; scale 1 of the sweep is
// the nominal case again. The paper's law converges on the rig (the report: about 4 % after 5
// trials; here the true arm angle, bound 6 %).
TEST(LawComparison, NominalCaseIsTheStudysExperimentOfTheLaw) {
  ExperimentConfig cfg;
  cfg.ilc.law = IlcLaw::kGradient;
  const LawResult r = compareLaw(cfg, IlcLaw::kGradient, 5, {1.0, 1.5});
  const study::StudyCaseResult s =
      study::runStudyCase(cfg, designExperiment(cfg), study::StudyCase{}, 5);
  EXPECT_EQ(r.max_error, s.max_error);
  EXPECT_EQ(r.max_abs_u, s.max_abs_u);
  EXPECT_EQ(r.trials_used, 6);
  ASSERT_EQ(r.mismatch.size(), 2u);
  EXPECT_EQ(r.mismatch[0].final_ratio, r.convergence.final_ratio);
  EXPECT_NE(r.mismatch[1].final_ratio, r.convergence.final_ratio);

  const LawResult n = compareLaw(ExperimentConfig{}, IlcLaw::kNormOptimal, 5, {});
  EXPECT_TRUE(n.convergence.converged);
  EXPECT_LT(n.convergence.final_ratio, 0.06);
  EXPECT_GT(n.max_abs_u, 0.0);
  EXPECT_LE(n.max_abs_u, ExperimentConfig{}.controller.u_max);
  EXPECT_THROW(compareLaw(cfg, IlcLaw::kGradient, -1, {}), std::invalid_argument);
}

// The frequency-domain verdict against the runs of the mismatch sweep: every linear law of the
// report's rig is called convergent at every scale and converges; a heuristic law without lead
// and with a high gain (the design test's divergent case) is called divergent and does not
// converge; the constrained law, nonlinear, has no verdict.
TEST(LawComparison, FrequencyVerdictAgreesWithTheRuns) {
  const ExperimentConfig cfg;
  for (IlcLaw law : {IlcLaw::kNormOptimal, IlcLaw::kHeuristic, IlcLaw::kGradient}) {
    SCOPED_TRACE(ilcLawName(law));
    const LawResult r = compareLaw(cfg, law, 10, {0.5, 1.0, 1.5});
    for (const MismatchPoint& m : r.mismatch) {
      SCOPED_TRACE("scale " + std::to_string(m.scale));
      ASSERT_TRUE(m.has_verdict);
      EXPECT_TRUE(m.frequency_holds) << m.frequency_max_factor;
      EXPECT_TRUE(m.converged);
      EXPECT_TRUE(m.agrees);
    }
  }
  ExperimentConfig bad = cfg;
  bad.ilc.heuristic.lead = 0;
  bad.ilc.heuristic.gain = 20.0;
  const LawResult d = compareLaw(bad, IlcLaw::kHeuristic, 10, {1.0});
  ASSERT_TRUE(d.mismatch[0].has_verdict);
  EXPECT_FALSE(d.mismatch[0].frequency_holds) << d.mismatch[0].frequency_max_factor;
  EXPECT_FALSE(d.mismatch[0].converged);
  EXPECT_TRUE(d.mismatch[0].agrees);
  const LawResult c = compareLaw(cfg, IlcLaw::kConstrained, 2, {1.0});
  EXPECT_FALSE(c.mismatch[0].has_verdict);
  EXPECT_TRUE(c.mismatch[0].agrees);
}

// The model-free law (model_free_ilc.hpp) on the simulated rig of paper.yaml with its
// imperfections: two trials per learning iteration (trials_used = 2 K + 1), the errors of the
// learning trials only, no frequency verdict (no operator). The target: within 6 % of
// max|e_0| after 20 learning iterations with the design model's Ja and k off by +50 % (the
// law has no model; only the LQG and the estimate are designed on the wrong one). Step 144.5:
// the gradient law's automatic step 1 / lambda_max on this rig (monotone below 289), probe
// 0.5 V. Measured: 0.209 % nominal, 0.191 % at x1.5, 0.222 % at x0.5; over steps 50 .. 250
// and probes 0.05 .. 2 V every case ends below 1.2 % at x0.5, 1 and 1.5 (docs/ilc-update.md).
TEST(LawComparison, ModelFreeLawUsesTwoTrialsPerIterationAndReachesTheTargetUnderMismatch) {
  ExperimentConfig cfg;
  cfg.ilc.law = IlcLaw::kModelFree;
  cfg.ilc.model_free.step = 144.5;
  cfg.ilc.model_free.probe = 0.5;
  const LawResult r = compareLaw(cfg, IlcLaw::kModelFree, 20, {1.5});
  EXPECT_EQ(r.trials_used, 41);
  EXPECT_EQ(r.max_error.size(), 21);
  EXPECT_EQ(r.clamped_learning, 0);
  EXPECT_TRUE(r.convergence.converged);
  EXPECT_LT(r.convergence.final_ratio, 0.06);
  ASSERT_EQ(r.mismatch.size(), 1u);
  EXPECT_FALSE(r.mismatch[0].has_verdict);
  EXPECT_TRUE(r.mismatch[0].agrees);
  EXPECT_TRUE(r.mismatch[0].converged);
  EXPECT_LE(r.mismatch[0].final_ratio, 0.06);

  // The study runs K adjoint trials; max|u| is over all 2 K + 1.
  const study::StudyCaseResult s =
      study::runStudyCase(cfg, designExperiment(cfg), study::StudyCase{}, 5);
  EXPECT_EQ(s.max_error.size(), 6);
  EXPECT_EQ(s.clamped.size(), 6);
  EXPECT_EQ(s.clamped_adjoint.size(), 5);
  const LawResult five = compareLaw(cfg, IlcLaw::kModelFree, 5, {});
  EXPECT_EQ(five.trials_used, 11);
  EXPECT_EQ(five.max_error, s.max_error);
  EXPECT_EQ(five.max_abs_u, s.max_abs_u);
  // The other laws: no adjoint trials.
  const study::StudyCaseResult g = study::runStudyCase(
      ExperimentConfig{}, designExperiment(ExperimentConfig{}), study::StudyCase{}, 2);
  EXPECT_EQ(g.clamped_adjoint.size(), 0);
}

}  // namespace
}  // namespace flexarm::compare
