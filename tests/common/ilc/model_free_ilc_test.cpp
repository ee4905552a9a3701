#include "ilc/model_free_ilc.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include "config/experiment_config.hpp"
#include "config/experiment_design.hpp"
#include "control/closed_loop.hpp"
#include "control/lqg.hpp"
#include "estimation/arm_angle_estimator.hpp"
#include "model/rig_simulator.hpp"

namespace flexarm {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

void expectInvalid(int N, const ModelFreeIlcSettings& s, const VectorXd& we,
                   const std::string& fragment) {
  try {
    const ModelFreeIlc law(N, s, we);
    FAIL() << "expected std::invalid_argument containing '" << fragment << "'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

ModelFreeIlcSettings settings(double step, double probe, double rho) {
  ModelFreeIlcSettings s;
  s.step = step;
  s.probe = probe;
  s.rho = rho;
  return s;
}

// Every bad setting is refused with its name and value in the message.
TEST(ModelFreeIlc, ConstructorNamesTheBadValue) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  expectInvalid(0, settings(1, 0.5, 0), VectorXd(), "samples = 0");
  expectInvalid(4, settings(0, 0.5, 0), VectorXd(), "step = 0");
  expectInvalid(4, settings(-2, 0.5, 0), VectorXd(), "step = -2");
  expectInvalid(4, settings(nan, 0.5, 0), VectorXd(), "step = nan");
  expectInvalid(4, settings(inf, 0.5, 0), VectorXd(), "step = inf");
  expectInvalid(4, settings(1, 0, 0), VectorXd(), "probe = 0");
  expectInvalid(4, settings(1, -0.25, 0), VectorXd(), "probe = -0.25");
  expectInvalid(4, settings(1, nan, 0), VectorXd(), "probe = nan");
  expectInvalid(4, settings(1, 0.5, -1e-3), VectorXd(), "rho = -0.001");
  expectInvalid(4, settings(1, 0.5, nan), VectorXd(), "rho = nan");
  expectInvalid(4, settings(1, 0.5, 0), VectorXd::Ones(3), "we.size = 3");
  expectInvalid(4, settings(1, 0.5, 0), VectorXd::Ones(3), "must be N = 4 or 0");
  VectorXd we = VectorXd::Ones(4);
  we(2) = -1.0;
  expectInvalid(4, settings(1, 0.5, 0), we, "we[2] = -1");
  we(2) = nan;
  expectInvalid(4, settings(1, 0.5, 0), we, "we[2] = nan");
  // Defaults: probe 0.5 V, rho 0; a good set is kept as given.
  const ModelFreeIlc law(4, settings(3, 0.5, 0));
  EXPECT_EQ(law.samples(), 4);
  EXPECT_EQ(law.settings().step, 3.0);
  EXPECT_EQ(ModelFreeIlcSettings{}.probe, 0.5);
  EXPECT_EQ(ModelFreeIlcSettings{}.rho, 0.0);
  EXPECT_TRUE(law.adjointTrials());
  EXPECT_EQ(law.linearOperator(), nullptr);
}

// adjointInput, measuredGradient and next against the header's formulas written out with the
// reversal J as a dense matrix (exact up to rounding: tolerance 1e-15 relative).
TEST(ModelFreeIlc, AdjointInputGradientAndNextAreTheFormulas) {
  const int N = 7;
  const VectorXd we = VectorXd::LinSpaced(N, 0.5, 2.0);
  const ModelFreeIlc law(N, settings(2.5, 0.3, 0.1), we);
  TrialData trial;
  trial.U = VectorXd::LinSpaced(N, -1.0, 1.0);
  trial.E = (VectorXd(N) << 0.1, -0.4, 0.2, 0.05, -0.3, 0.7, -0.2).finished();
  trial.adjoint_E = (VectorXd(N) << 0.09, -0.35, 0.1, 0.0, -0.2, 0.6, -0.25).finished();

  const MatrixXd J = MatrixXd::Identity(N, N).rowwise().reverse();
  const VectorXd weE = we.cwiseProduct(trial.E);
  const double alpha = 0.3 / weE.cwiseAbs().maxCoeff();  // max|We E| = 2 * 0.7 = 1.4
  EXPECT_DOUBLE_EQ(law.probeScale(trial.E), alpha);

  const VectorXd U_adj = trial.U + alpha * J * weE;
  const VectorXd adj = law.adjointInput(trial);
  ASSERT_EQ(adj.size(), N);
  EXPECT_LE((adj - U_adj).cwiseAbs().maxCoeff(), 1e-15);
  // The probe is `probe` volts at its largest.
  EXPECT_NEAR((adj - trial.U).cwiseAbs().maxCoeff(), 0.3, 1e-15);

  const VectorXd g = J * (trial.E - trial.adjoint_E) / alpha;
  const VectorXd measured = law.measuredGradient(trial);
  ASSERT_EQ(measured.size(), N);
  EXPECT_LE((measured - g).cwiseAbs().maxCoeff(), 1e-15 * g.cwiseAbs().maxCoeff());

  const VectorXd U_next = trial.U + 2.5 * (g - 0.1 * trial.U);
  const VectorXd next = law.next(trial);
  ASSERT_EQ(next.size(), N);
  EXPECT_LE((next - U_next).cwiseAbs().maxCoeff(), 1e-14 * U_next.cwiseAbs().maxCoeff());

  // A zero error: alpha = 1, the adjoint trial is the learning trial, the gradient zero.
  TrialData zero{trial.U, VectorXd::Zero(N), VectorXd(), VectorXd::Zero(N)};
  EXPECT_EQ(law.probeScale(zero.E), 1.0);
  EXPECT_EQ(law.adjointInput(zero), trial.U);
  EXPECT_EQ(law.next(zero), trial.U - 2.5 * 0.1 * trial.U);

  // Wrong lengths: empty results, NaN scale, no throw.
  TrialData bad = trial;
  bad.adjoint_E = VectorXd::Zero(N - 1);
  EXPECT_EQ(law.next(bad).size(), 0);
  EXPECT_EQ(law.measuredGradient(bad).size(), 0);
  bad = trial;
  bad.E = VectorXd::Zero(N + 1);
  EXPECT_EQ(law.adjointInput(bad).size(), 0);
  EXPECT_TRUE(std::isnan(law.probeScale(bad.E)));
  bad = trial;
  bad.U = VectorXd::Zero(2);
  EXPECT_EQ(law.adjointInput(bad).size(), 0);
  EXPECT_EQ(law.next(bad).size(), 0);
}

// The closed loop of deploy/config/paper.yaml (N = 375) with the simulator's imperfections off,
// the model-free law of the example (step 144.5 = 1/lambda_max, probe 0.5 V).
struct PaperRig {
  ExperimentConfig cfg;
  ExperimentDesign d;
};

PaperRig paperRig() {
  PaperRig r;
  r.cfg = loadExperimentConfig(std::string(FLEXARM_SOURCE_DIR) + "/deploy/config/paper.yaml");
  r.cfg.simulator.imperfections = false;
  r.cfg.ilc.law = IlcLaw::kModelFree;
  r.cfg.ilc.model_free = settings(144.5, 0.5, 0.0);
  r.d = designExperiment(r.cfg);
  return r;
}

// E = r(1 .. N) - theta_a_hat(1 .. N) of one trial with feed-forward U, simulated as the
// in-process study does (tools/study/estimator_study.cpp): RigSimulator, LqgController and the
// eq. (10) estimator, step by step. Without imperfections the rig integrates the plant by its
// exact ZOH (c2dZoh, as the design model), and the controller's limits never act here (|u| and
// its steps are checked against controller.u_max, du_max, so the study's clamp is left out).
VectorXd rigTrial(const PaperRig& r, const VectorXd& U) {
  const int N = r.d.N;
  RigSimulator rig(r.cfg.simulator, r.cfg.sample_time);
  rig.reset(0);
  LqgController lqg(r.d.lqg);
  const std::unique_ptr<ArmAngleEstimator> estimator =
      makeArmAngleEstimator("accelerometer", estimatorParams(r.cfg));
  const VectorXd& ref = r.d.reference.angle;
  VectorXd theta_hat(N + 1);
  double last_u = 0.0;
  for (int t = 0; t <= N; ++t) {
    const RigMeasurement m = rig.measure();
    theta_hat(t) = estimator->step({m.theta_m, m.arm_acc, m.theta_a_encoder});
    if (t < N) {
      const double u = lqg.step(m.theta_m, ref(t), U(t)).u_fb + U(t);
      EXPECT_LT(std::abs(u), r.cfg.controller.u_max);
      EXPECT_LT(std::abs(u - last_u), r.cfg.controller.du_max);
      last_u = u;
      rig.apply(u);
    }
  }
  return ref.tail(N) - theta_hat.tail(N);
}

// The same trial on the design's discrete closed loop (closed_loop.hpp) read through the eq. (10)
// estimate row: z(t+1) = A z + B_ref r(t) + B_ilc u(t), theta_a_hat(t) = estimate_row z(t).
VectorXd discreteTrial(const PaperRig& r, const VectorXd& U) {
  const ClosedLoop& cl = r.d.closed_loop;
  const int N = r.d.N;
  VectorXd z = VectorXd::Zero(cl.A.rows());
  VectorXd E(N);
  for (int t = 0; t < N; ++t) {
    z = cl.A * z + cl.B_ref * r.d.ref_in(t) + cl.B_ilc * U(t);
    E(t) = r.d.ref_out(t) - r.d.estimate_row.dot(z);
  }
  return E;
}

// THE identity the law rests on: the adjoint trial measures Tu^T We E(k). Trial k is the
// trial after one norm-optimal update of paper.yaml (U(1) = the Riccati update of E(0), a
// realistic, smooth input of some volts). E is of the eq. (10) estimate, what the learner learns
// from, so the reference is Tu of liftClosedLoop(closed loop, d.estimate_row, N), formed here.
// Simulation: the rig simulator with imperfections off is the exact ZOH of the continuous plant,
// the same discrete model as the design, so its trials are the discrete closed loop's up to
// rounding (measured: max|E_rig - E_discrete| = 3.6e-15 rad for max|E| = 0.19 rad; bound here
// 1e-12 of max|E|): the 1e-9 test runs on the rig simulator itself, the in-process study's
// simulation, and no looser rig-only test is needed.
// Tolerance: 1e-9 of max|Tu^T We E| (the bound). Measured: 3.8e-14 .. 5.8e-14 for the
// four cases (U = 0 and U(1), We = I and varied), i.e. rounding of E (~1e-16 rad) divided by
// alpha = probe / max|We E| and summed over N = 375 samples.
TEST(ModelFreeIlc, MeasuredAdjointIsTuTransposeEOnTheNoiseFreeRig) {
  const PaperRig r = paperRig();
  const int N = r.d.N;
  ASSERT_EQ(N, 375);
  ExperimentConfig nominal_cfg = r.cfg;
  nominal_cfg.ilc.law = IlcLaw::kNormOptimal;
  const ExperimentDesign nominal = designExperiment(nominal_cfg);
  const VectorXd E0 = rigTrial(r, VectorXd::Zero(N));
  const VectorXd U1 = nominal.learning_law->next(TrialData{VectorXd::Zero(N), E0, {}, {}});
  ASSERT_EQ(U1.size(), N);
  ASSERT_GT(U1.cwiseAbs().maxCoeff(), 0.1);

  const MatrixXd Tu = liftClosedLoop(r.d.closed_loop, r.d.estimate_row, N).Tu;
  const ModelFreeIlc& law = dynamic_cast<const ModelFreeIlc&>(*r.d.learning_law);
  // Two weightings: the config's (We = I) and one that varies per sample (a misplaced We or a
  // reversal applied on the wrong side shows).
  const ModelFreeIlc weighted(N, r.cfg.ilc.model_free, VectorXd::LinSpaced(N, 0.5, 2.0));
  for (const VectorXd& U : {VectorXd(VectorXd::Zero(N)), U1}) {
    TrialData trial;
    trial.U = U;
    trial.E = rigTrial(r, U);
    const double e_discrete = (trial.E - discreteTrial(r, U)).cwiseAbs().maxCoeff();
    EXPECT_LE(e_discrete, 1e-12 * trial.E.cwiseAbs().maxCoeff());
    for (const ModelFreeIlc* l : {&law, &weighted}) {
      const VectorXd we =
          l == &law ? VectorXd(VectorXd::Ones(N)) : VectorXd(VectorXd::LinSpaced(N, 0.5, 2.0));
      const VectorXd U_adj = l->adjointInput(trial);
      ASSERT_EQ(U_adj.size(), N);
      EXPECT_NEAR((U_adj - U).cwiseAbs().maxCoeff(), 0.5, 1e-12);  // the probe
      trial.adjoint_E = rigTrial(r, U_adj);
      const VectorXd measured = l->measuredGradient(trial);
      ASSERT_EQ(measured.size(), N);
      const VectorXd expected = Tu.transpose() * we.cwiseProduct(trial.E);
      const double scale = expected.cwiseAbs().maxCoeff();
      const double error = (measured - expected).cwiseAbs().maxCoeff() / scale;
      EXPECT_LE(error, 1e-9);
      std::printf(
          "  max|U| %.3g V, max|E| %.3e rad, max|Tu^T We E| %.6e, relative error %.3e, "
          "max|E_rig - E_discrete| %.3e\n",
          U.cwiseAbs().maxCoeff(), trial.E.cwiseAbs().maxCoeff(), scale, error, e_discrete);
      // The update is the gradient step with the model's gradient.
      const VectorXd next = l->next(trial);
      const VectorXd U_next = U + 144.5 * expected;
      EXPECT_LE((next - U_next).cwiseAbs().maxCoeff(), 1e-9 * 144.5 * scale);
    }
  }
}

}  // namespace
}  // namespace flexarm
