#include "ilc/lifted_ilc.hpp"

#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

#include "config/experiment_config.hpp"
#include "config/experiment_design.hpp"
#include "control/closed_loop.hpp"
#include "reference_data.hpp"

namespace flexarm {
namespace {

using test::referenceData;
using test::relativeError;
using test::vectorOf;

ExperimentConfig paperConfig() {
  ExperimentConfig cfg;  // defaults are the report set-up of paper_setup.json
  cfg.ilc.lambda = referenceData()["ilc"]["lambda"].get<double>();
  cfg.ilc.rho = referenceData()["ilc"]["rho"].get<double>();
  return cfg;
}

const ExperimentDesign& nominal() {
  static const ExperimentDesign d = designExperiment(paperConfig(), DesignOptions{/*lifted=*/true});
  return d;
}

// Reference: paper_setup.json "ilc" (Octave: Q, L formed with the same formulas). 1e-6 relative.
TEST(LiftedIlc, MatricesMatchReference) {
  const auto& ref = referenceData()["ilc"];
  const LiftedIlc& ilc = *nominal().ilc;
  EXPECT_NEAR(ilc.Q()(0, 0), ref["Q_11"].get<double>(), 1e-6 * ref["Q_11"].get<double>());
  EXPECT_NEAR(ilc.L()(0, 0), ref["L_11"].get<double>(), 1e-6 * ref["L_11"].get<double>());
  EXPECT_NEAR(ilc.Q().trace(), ref["Q_trace"].get<double>(), 1e-6 * ref["Q_trace"].get<double>());
  Eigen::BDCSVD<Eigen::MatrixXd> sq(ilc.Q()), sl(ilc.L());
  EXPECT_NEAR(sq.singularValues()(0), ref["Q_norm2"].get<double>(), 1e-6);
  EXPECT_NEAR(sl.singularValues()(0) / ref["L_norm2"].get<double>(), 1.0, 1e-6);
}

// Reference: paper_setup.json cases[name].emax (max|e_k|, k = 0..20) and spectral_radius.
// The design is always nominal; the true plant scales k and Ja; "est" cases learn on the
// eq. (10) estimate with the nominal Ja/k. Tolerance 1e-6 relative per iteration.
void checkCase(const nlohmann::json& c) {
  SCOPED_TRACE(c["name"].get<std::string>());
  const ExperimentDesign& d = nominal();
  FlexibleJointParams truth;
  truth.k *= c["kscale"].get<double>();
  truth.Ja *= c["Jascale"].get<double>();
  const ClosedLoop cl = composeClosedLoop(truth, 0.016, d.lqg);
  const LiftedChannel arm = liftClosedLoop(cl, cl.C_arm, d.N);
  const bool est = c["name"].get<std::string>().rfind("est", 0) == 0;
  const LiftedChannel learn =
      est ? liftClosedLoop(cl, accelerometerEstimateRow(cl, 5.0, 0.0991 / 35.1), d.N) : arm;
  const IlcPrediction p =
      predictIlc(*d.ilc, {learn.Tu, learn.Tr, arm.Tu, arm.Tr}, d.ref_in, d.ref_out, 20);
  EXPECT_LT(relativeError(p.max_error, vectorOf(c["emax"])), 1e-6);
  EXPECT_LT(relativeError(p.rms_error, vectorOf(c["erms"])), 1e-6);
  EXPECT_NEAR(p.spectral_radius, c["spectral_radius"].get<double>(), 1e-8);
  EXPECT_NEAR(p.norm2, c["norm2_iteration"].get<double>(), 1e-8);
}

TEST(LiftedIlc, EveryReferenceCaseIsReproduced) {
  const auto& cases = referenceData()["cases"];
  ASSERT_EQ(cases.size(), 14u);
  for (const auto& c : cases) checkCase(c);
}

// The lifted update U5 reproduces the reference's cross-check of lifted vs recursion (1e-6).
TEST(LiftedIlc, FifthIterateMatchesCrossCheck) {
  const IlcPrediction p = predictNominal(nominal(), 5, false);
  const auto& ref = referenceData()["crosscheck"];
  EXPECT_NEAR(p.max_error(5) / ref["emax_U5_lifted"].get<double>(), 1.0, 1e-6);
  EXPECT_NEAR(p.final_input.cwiseAbs().maxCoeff() / ref["umax_U5"].get<double>(), 1.0, 1e-6);
}

// Analytic property: with Wu = 0, Q = I; with Tu = I, L = (lambda + 1)^{-1} I.
TEST(LiftedIlc, AnalyticSpecialCases) {
  const int N = 5;
  IlcWeights w;
  w.lambda = 0.25;
  w.rho = 0.0;
  const LiftedIlc ilc(Eigen::MatrixXd::Identity(N, N), w);
  EXPECT_LT((ilc.Q() - Eigen::MatrixXd::Identity(N, N)).norm(), 1e-15);
  EXPECT_LT((ilc.L() - Eigen::MatrixXd::Identity(N, N) / 1.25).norm(), 1e-15);
  const Eigen::VectorXd U = Eigen::VectorXd::Ones(N), E = Eigen::VectorXd::Constant(N, 2.0);
  EXPECT_LT((ilc.update(U, E) - (U + E / 1.25)).norm(), 1e-15);
  EXPECT_EQ(ilc.update(Eigen::VectorXd::Ones(N - 1), E).size(), 0);
}

// Property: the update is the minimiser of the criterion: its gradient vanishes,
// Tu^T We (Tu (U+ - U) - E) + Wu U+ + lambda (U+ - U) = 0.
TEST(LiftedIlc, UpdateMinimisesTheCriterion) {
  const ExperimentDesign& d = nominal();
  const double lambda = paperConfig().ilc.lambda, rho = paperConfig().ilc.rho;
  Eigen::VectorXd U = Eigen::VectorXd::Zero(d.N);
  for (int t = 0; t < d.N; ++t) U(t) = 0.01 * std::cos(0.03 * t);
  const Eigen::VectorXd E = d.ref_out - d.arm.Tr * d.ref_in - d.arm.Tu * U;
  const Eigen::VectorXd Un = d.ilc->update(U, E);
  const Eigen::VectorXd grad = d.arm.Tu.transpose() * (d.arm.Tu * (Un - U) - E) + rho * Un +
                               lambda * (Un - U);
  EXPECT_LT(grad.norm(), 1e-10 * (d.arm.Tu.transpose() * E).norm());
}

// Q, L and R as first written: Cholesky solves of A2 Q = A1, A1 L = Tu^T We, A2 R = Tu^T We
// (A1 = lambda I + Tu^T We Tu, A2 = Wu + A1), Tu^T We Tu a dense product.
struct SolvedMatrices {
  Eigen::MatrixXd Q, L, R;
};

SolvedMatrices solvedMatrices(const Eigen::MatrixXd& Tu, const IlcWeights& w) {
  const Eigen::Index N = Tu.rows();
  const Eigen::VectorXd we = w.we.size() ? w.we : Eigen::VectorXd::Ones(N);
  const Eigen::VectorXd wu = w.wu.size() ? w.wu : Eigen::VectorXd::Constant(N, w.rho);
  const Eigen::MatrixXd TuTWe = Tu.transpose() * we.asDiagonal();
  Eigen::MatrixXd A1 = TuTWe * Tu;
  A1.diagonal().array() += w.lambda;
  Eigen::MatrixXd A2 = A1;
  A2.diagonal() += wu;
  const Eigen::LLT<Eigen::MatrixXd> llt2(A2);
  EXPECT_EQ(llt2.info(), Eigen::Success);
  SolvedMatrices out;
  out.Q = llt2.solve(A1);
  if (w.lambda > 0.0) {
    const Eigen::LLT<Eigen::MatrixXd> llt1(A1);
    EXPECT_EQ(llt1.info(), Eigen::Success);
    out.L = llt1.solve(TuTWe);
  } else {
    out.R = llt2.solve(TuTWe);
  }
  return out;
}

double relDiff(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).norm() / b.norm();
}

// The report's weights, lambda = 0, Wu = 0, and time-varying We(t) (zero outside N/6 .. 2N/3)
// and Wu(t) (ten times larger at the end).
std::vector<std::pair<std::string, IlcWeights>> weightCases(int N) {
  const IlcWeights paper = [] {
    IlcWeights w;
    w.lambda = paperConfig().ilc.lambda;
    w.rho = paperConfig().ilc.rho;
    return w;
  }();
  std::vector<std::pair<std::string, IlcWeights>> cases{{"report", paper}};
  IlcWeights w = paper;
  w.lambda = 0.0;
  cases.emplace_back("lambda = 0", w);
  w = paper;
  w.rho = 0.0;
  cases.emplace_back("Wu = 0", w);
  for (double lambda : {paper.lambda, 0.0}) {
    w = paper;
    w.lambda = lambda;
    w.we = Eigen::VectorXd::Zero(N);
    w.we.segment(N / 6, N / 2).setConstant(2.0);
    w.wu = Eigen::VectorXd::Constant(N, paper.rho);
    w.wu.tail(N / 3).setConstant(10.0 * paper.rho);
    cases.emplace_back(lambda > 0.0 ? "time-varying" : "time-varying, lambda = 0", w);
  }
  return cases;
}

// Q = I - A2^{-1} Wu and L = A1^{-1} Tu^T We from the two inverses, with the FFT products of a
// Toeplitz Tu (the lifted closed loop, N = 375) and with dense ones (the same Tu with one entry
// changed, so no longer Toeplitz), equal the solves of the first formulas: 1e-9 relative
// (Frobenius; measured: 2e-14 at most). R through the update from U = 0.
TEST(LiftedIlc, MatricesEqualTheCholeskySolves) {
  const ExperimentDesign& d = nominal();
  ASSERT_EQ(d.N, 375);
  Eigen::MatrixXd dense = d.arm.Tu;
  dense(200, 100) *= 1.0 + 1e-6;
  const Eigen::VectorXd E = d.ref_out - d.arm.Tr * d.ref_in;
  const Eigen::MatrixXd* toeplitz = &d.arm.Tu;
  for (const Eigen::MatrixXd* Tu : {toeplitz, const_cast<const Eigen::MatrixXd*>(&dense)}) {
    for (const auto& [name, w] : weightCases(d.N)) {
      SCOPED_TRACE(name + (Tu == &dense ? ", dense Tu" : ", Toeplitz Tu"));
      const LiftedIlc ilc(*Tu, w);
      const SolvedMatrices want = solvedMatrices(*Tu, w);
      EXPECT_LT(relDiff(ilc.Q(), want.Q), 1e-9);
      if (w.lambda > 0.0) {
        EXPECT_LT(relDiff(ilc.L(), want.L), 1e-9);
      } else {
        EXPECT_FALSE(ilc.hasL());
        EXPECT_LT(relDiff(ilc.update(Eigen::VectorXd::Zero(d.N), E), want.R * E), 1e-9);
      }
    }
  }
}

TEST(LiftedIlc, RejectsBadWeights) {
  IlcWeights w;
  w.lambda = -1.0;
  EXPECT_THROW(LiftedIlc(Eigen::MatrixXd::Identity(3, 3), w), std::invalid_argument);
  w.lambda = 0.0;  // lambda = 0 needs Wu > 0: Tu^T We Tu alone is singular for a real Tu
  w.rho = 0.0;
  EXPECT_THROW(LiftedIlc(Eigen::MatrixXd::Identity(3, 3), w), std::invalid_argument);
  w.rho = 0.1;
  w.lambda = 1.0;
  w.we = Eigen::VectorXd::Ones(2);
  EXPECT_THROW(LiftedIlc(Eigen::MatrixXd::Identity(3, 3), w), std::invalid_argument);
  w.we = Eigen::Vector3d(1, -1, 1);
  try {
    LiftedIlc bad(Eigen::MatrixXd::Identity(3, 3), w);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("we[1]"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace flexarm
