#include "ilc/riccati_ilc.hpp"

#include <gtest/gtest.h>

#include <random>
#include <string>

#include "config/experiment_config.hpp"
#include "config/experiment_design.hpp"
#include "control/closed_loop.hpp"
#include "control/dare.hpp"
#include "ilc/lifted_ilc.hpp"

namespace flexarm {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

double relDiff(const VectorXd& a, const VectorXd& b) { return (a - b).norm() / b.norm(); }

// The report's set-up (T = 0.016 s) with a trial of `duration` seconds, lifted matrices formed.
ExperimentDesign liftedDesign(double duration) {
  ExperimentConfig cfg;
  cfg.reference.duration = duration;
  return designExperiment(cfg, DesignOptions{/*lifted=*/true});
}

const ExperimentDesign& paper() {  // N = 375
  static const ExperimentDesign d = liftedDesign(6.0);
  return d;
}

struct LongTrial {  // N = 2000: the design without lifted matrices, and Tu alone
  ExperimentDesign d;
  MatrixXd Tu;
};

const LongTrial& longTrial() {
  static const LongTrial t = [] {
    ExperimentConfig cfg;
    cfg.reference.duration = 32.0;
    LongTrial out{designExperiment(cfg), MatrixXd()};
    out.Tu = liftClosedLoop(out.d.closed_loop, out.d.closed_loop.C_arm, out.d.N).Tu;
    return out;
  }();
  return t;
}

// An input in the middle of learning and the error it leaves on the model.
VectorXd someInput(int N) {
  VectorXd U(N);
  for (int t = 0; t < N; ++t) U(t) = 0.01 * std::cos(0.03 * t) + 0.002 * std::sin(0.7 * t);
  return U;
}

VectorXd errorOf(const ExperimentDesign& d, const VectorXd& U) {
  return d.ref_out - d.arm.Tr * d.ref_in - d.arm.Tu * U;
}

struct WeightCase {
  std::string name;
  IlcWeights weights;
};

// Wu = 0 / Wu > 0, lambda = 0 / lambda > 0, and time-varying We(t), Wu(t): the error weighted
// only between N/6 and 2N/3 (twice as much), the input weighted ten times more at the end.
std::vector<WeightCase> weightCases(int N) {
  const double lambda = 0.0023713737, rho = 0.00023713737;
  std::vector<WeightCase> cases;
  auto add = [&cases](const std::string& name, double l, double r) {
    WeightCase c;
    c.name = name;
    c.weights.lambda = l;
    c.weights.rho = r;
    cases.push_back(c);
  };
  add("Wu = 0, lambda > 0", lambda, 0.0);
  add("Wu > 0, lambda = 0", 0.0, rho);
  add("Wu > 0, lambda > 0", lambda, rho);
  for (double l : {lambda, 0.0}) {
    WeightCase c;
    c.name = l > 0.0 ? "time-varying, lambda > 0" : "time-varying, lambda = 0";
    c.weights.lambda = l;
    c.weights.we = VectorXd::Zero(N);
    c.weights.we.segment(N / 6, N / 2).setConstant(2.0);
    c.weights.wu = VectorXd::Constant(N, rho);
    c.weights.wu.tail(N / 3).setConstant(10.0 * rho);
    cases.push_back(c);
  }
  return cases;
}

RiccatiIlc riccatiFor(const ExperimentDesign& d, const IlcWeights& w) {
  return RiccatiIlc(d.closed_loop.A, d.closed_loop.B_ilc, d.closed_loop.C_arm, d.N, w);
}

// Tu^T We Tu for diagonal We (Tu lower triangular: a symmetric rank-N update).
MatrixXd gram(const MatrixXd& Tu, const VectorXd& we) {
  const MatrixXd Tw = we.cwiseSqrt().asDiagonal() * Tu;
  MatrixXd G = MatrixXd::Zero(Tu.cols(), Tu.cols());
  G.selfadjointView<Eigen::Lower>().rankUpdate(Tw.transpose());
  return G.selfadjointView<Eigen::Lower>();
}

// The lifted minimiser of eq. (16) written out: (Wu + lambda I + Tu^T We Tu) U+ =
// lambda U + Tu^T We (E + Tu U), by a dense Cholesky solve (the same U(k+1) as eqs. 18-20).
// `G` = Tu^T We Tu.
VectorXd liftedMinimiser(const MatrixXd& Tu, const MatrixXd& G, const IlcWeights& w,
                         const VectorXd& U, const VectorXd& E) {
  const Eigen::Index N = Tu.rows();
  const VectorXd we = w.we.size() ? w.we : VectorXd::Ones(N);
  const VectorXd wu = w.wu.size() ? w.wu : VectorXd::Constant(N, w.rho);
  MatrixXd A2 = G;
  A2.diagonal() += wu;
  A2.diagonal().array() += w.lambda;
  Eigen::LLT<MatrixXd> llt(A2);
  EXPECT_EQ(llt.info(), Eigen::Success);
  return llt.solve(w.lambda * U + Tu.transpose() * we.cwiseProduct(E + Tu * U));
}

VectorXd liftedMinimiser(const MatrixXd& Tu, const IlcWeights& w, const VectorXd& U,
                         const VectorXd& E) {
  return liftedMinimiser(Tu, gram(Tu, w.we.size() ? w.we : VectorXd::Ones(Tu.rows())), w, U, E);
}

// The Riccati recursion and LiftedIlc (eqs. 18-20 with Q and L, or Q and R for lambda = 0)
// give the same U(k+1): 1e-9 relative (measured: about 1e-15).
TEST(RiccatiIlc, AgreesWithLiftedIlcOnThePaperTrial) {
  const ExperimentDesign& d = paper();
  ASSERT_EQ(d.N, 375);
  const VectorXd U = someInput(d.N), E = errorOf(d, U);
  for (const WeightCase& c : weightCases(d.N)) {
    SCOPED_TRACE(c.name);
    const LiftedIlc lifted(d.arm.Tu, c.weights);
    const RiccatiIlc riccati = riccatiFor(d, c.weights);
    const VectorXd want = lifted.update(U, E);
    EXPECT_LT(relDiff(riccati.update(U, E), want), 1e-9);
    // A step from U = 0 on the trial-0 error as well (the learner's first update).
    const VectorXd E0 = errorOf(d, VectorXd::Zero(d.N));
    EXPECT_LT(relDiff(riccati.update(VectorXd::Zero(d.N), E0),
                      lifted.update(VectorXd::Zero(d.N), E0)),
              1e-9);
  }
}

// N = 2000: against the dense lifted minimiser; 1e-9 relative.
TEST(RiccatiIlc, AgreesWithTheLiftedSolutionOnALongTrial) {
  const LongTrial& lt = longTrial();
  const ExperimentDesign& d = lt.d;
  ASSERT_EQ(d.N, 2000);
  EXPECT_FALSE(d.lifted);
  const VectorXd U = someInput(d.N);
  const VectorXd E = d.ref_out - d.armChannel().applyTr(d.ref_in) - lt.Tu * U;
  const std::vector<WeightCase> cases = weightCases(d.N);
  const MatrixXd G_identity = gram(lt.Tu, VectorXd::Ones(d.N));
  const MatrixXd G_windowed = gram(lt.Tu, cases[3].weights.we);  // both time-varying cases
  for (const WeightCase& c : cases) {
    SCOPED_TRACE(c.name);
    const MatrixXd& G = c.weights.we.size() ? G_windowed : G_identity;
    EXPECT_LT(relDiff(riccatiFor(d, c.weights).update(U, E),
                      liftedMinimiser(lt.Tu, G, c.weights, U, E)),
              1e-9);
  }
  // The updater the design made from the config is this recursion.
  EXPECT_LT(relDiff(d.updater->update(U, E), liftedMinimiser(lt.Tu, G_identity, d.weights, U, E)),
            1e-9);
}

// A MIMO system (n = 5, m = 2, p = 3, random, stable) against its block lifted matrix
// Tu(i, j) = C A^{i-j} B (p x m blocks), with per-sample weights: 1e-9 relative.
TEST(RiccatiIlc, MimoAgreesWithTheBlockLiftedSolution) {
  std::mt19937 gen(7);
  std::normal_distribution<double> g(0.0, 1.0);
  const int n = 5, m = 2, p = 3, N = 40;
  MatrixXd A = MatrixXd::NullaryExpr(n, n, [&] { return g(gen); });
  A *= 0.9 / Eigen::EigenSolver<MatrixXd>(A).eigenvalues().cwiseAbs().maxCoeff();
  const MatrixXd B = MatrixXd::NullaryExpr(n, m, [&] { return g(gen); });
  const MatrixXd C = MatrixXd::NullaryExpr(p, n, [&] { return g(gen); });
  MatrixXd Tu = MatrixXd::Zero(N * p, N * m);
  MatrixXd Ak = MatrixXd::Identity(n, n);
  for (int lag = 0; lag < N; ++lag) {  // block (i, i - lag) = C A^lag B
    const MatrixXd blk = C * Ak * B;
    for (int i = lag; i < N; ++i) Tu.block(i * p, (i - lag) * m, p, m) = blk;
    Ak = A * Ak;
  }
  IlcWeights w;
  w.lambda = 0.01;
  w.we = VectorXd::NullaryExpr(N * p, [&] { return std::abs(g(gen)); });
  w.wu = VectorXd::NullaryExpr(N * m, [&] { return 0.1 * std::abs(g(gen)); });
  const VectorXd U = VectorXd::NullaryExpr(N * m, [&] { return g(gen); });
  const VectorXd E = VectorXd::NullaryExpr(N * p, [&] { return g(gen); });
  const RiccatiIlc riccati(A, B, C, N, w);
  EXPECT_EQ(riccati.inputs(), m);
  EXPECT_EQ(riccati.outputs(), p);
  EXPECT_LT(relDiff(riccati.update(U, E), liftedMinimiser(Tu, w, U, E)), 1e-9);
  EXPECT_LT(relDiff(riccati.applyTu(U), Tu * U), 1e-12);
  EXPECT_EQ(riccati.update(U.head(N * m - 1), E).size(), 0);
  EXPECT_EQ(riccati.update(U, E.head(N * p - 1)).size(), 0);
}

// The adjoint used by the matrix-free analysis: Q^T y and R^T y equal LiftedIlc's, and
// solveNormal inverts Wu + lambda I + Tu^T We Tu (dense solve). 1e-9 relative.
TEST(RiccatiIlc, AdjointAndNormalSolveMatchTheLiftedMatrices) {
  const ExperimentDesign& d = paper();
  const VectorXd y = someInput(d.N);
  for (const WeightCase& c : weightCases(d.N)) {
    SCOPED_TRACE(c.name);
    const LiftedIlc lifted(d.arm.Tu, c.weights);
    const RiccatiIlc riccati = riccatiFor(d, c.weights);
    VectorXd qt_l, rt_l, qt_r, rt_r;
    lifted.updateAdjoint(y, qt_l, rt_l);
    riccati.updateAdjoint(y, qt_r, rt_r);
    EXPECT_LT(relDiff(qt_r, qt_l), 1e-9);
    EXPECT_LT(relDiff(rt_r, rt_l), 1e-9);
    const VectorXd x = riccati.solveNormal(y);
    const VectorXd wu = c.weights.wu.size() ? c.weights.wu : VectorXd::Constant(d.N, c.weights.rho);
    const VectorXd we = c.weights.we.size() ? c.weights.we : VectorXd::Ones(d.N);
    const VectorXd back = wu.cwiseProduct(x) + c.weights.lambda * x +
                          d.arm.Tu.transpose() * we.cwiseProduct(d.arm.Tu * x);
    EXPECT_LT(relDiff(back, y), 1e-9);
  }
}

// The arm's closed loop (n = 8, m = p = 1) runs the fixed-size sweeps; the same loop with a
// ninth state that neither the input nor the output sees (A = blkdiag(A, 0.5), B = [B; 0],
// C = [C 0]: the same Tu, the same minimiser) runs the general ones. They agree to 1e-12
// relative on update, solveNormal, applyTu and the adjoint (measured: 3e-15 at most), for every
// weight case on the report's trial and on the 2000-sample one.
TEST(RiccatiIlc, ArmPathEqualsTheGeneralPath) {
  for (const ExperimentDesign* d : {&paper(), &longTrial().d}) {
    const ClosedLoop& cl = d->closed_loop;
    ASSERT_EQ(cl.A.rows(), 8);
    MatrixXd A9 = MatrixXd::Zero(9, 9);
    A9.topLeftCorner(8, 8) = cl.A;
    A9(8, 8) = 0.5;
    MatrixXd B9 = MatrixXd::Zero(9, 1);
    B9.topRows(8) = cl.B_ilc;
    MatrixXd C9 = MatrixXd::Zero(1, 9);
    C9.leftCols(8) = cl.C_arm;
    const VectorXd U = someInput(d->N);
    VectorXd E(d->N);
    for (int t = 0; t < d->N; ++t) E(t) = 0.02 * std::sin(0.011 * t) - 0.001 * std::cos(0.9 * t);
    for (const WeightCase& c : weightCases(d->N)) {
      SCOPED_TRACE(c.name + ", N = " + std::to_string(d->N));
      const RiccatiIlc arm(cl.A, cl.B_ilc, cl.C_arm, d->N, c.weights);
      const RiccatiIlc general(A9, B9, C9, d->N, c.weights);
      ASSERT_EQ(general.states(), 9);
      EXPECT_LT(relDiff(arm.update(U, E), general.update(U, E)), 1e-12);
      EXPECT_LT(relDiff(arm.solveNormal(U), general.solveNormal(U)), 1e-12);
      EXPECT_LT(relDiff(arm.applyTu(U), general.applyTu(U)), 1e-12);
      VectorXd qt_a, rt_a, qt_g, rt_g;
      arm.updateAdjoint(U, qt_a, rt_a);
      general.updateAdjoint(U, qt_g, rt_g);
      EXPECT_LT(relDiff(qt_a, qt_g), 1e-12);
      EXPECT_LT(relDiff(rt_a, rt_g), 1e-12);
      EXPECT_LT((arm.gain(d->N / 2) - general.gain(d->N / 2).leftCols(8)).norm(),
                1e-12 * arm.gain(d->N / 2).norm());
    }
  }
}

// The recursion is time-varying: K_t at the start of a long trial is the stationary gain of the
// infinite-horizon problem (solveDare, SDA, on the cross-weighted problem rewritten without the
// cross term), while near the end, where P_t -> 0, it is far from it.
TEST(RiccatiIlc, GainIsStationaryEarlyAndTimeVaryingNearTheEnd) {
  const ExperimentDesign& d = paper();
  IlcWeights w;
  w.lambda = 0.0023713737;
  w.rho = 0.00023713737;
  const RiccatiIlc riccati = riccatiFor(d, w);
  const MatrixXd& A = d.closed_loop.A;
  const MatrixXd B = d.closed_loop.B_ilc;
  const Eigen::RowVectorXd Ct = d.closed_loop.C_arm * A;
  const double Dt = d.closed_loop.C_arm.dot(d.closed_loop.B_ilc);
  // Stage cost 1/2 |Ct z + Dt v|^2 + 1/2 (rho + lambda) v^2: R = Dt^2 + rho + lambda,
  // cross term Nc = Ct^T Dt; v = vbar - R^{-1} Nc^T z turns it into a DARE without cross term.
  const double R = Dt * Dt + w.rho + w.lambda;
  const Eigen::VectorXd Nc = Ct.transpose() * Dt;
  const MatrixXd Abar = A - B * Nc.transpose() / R;
  const MatrixXd Qbar = Ct.transpose() * Ct - Nc * Nc.transpose() / R;
  const DareResult dare = solveDare(Abar, B, Qbar, MatrixXd::Constant(1, 1, R));
  const Eigen::RowVectorXd K_inf = dare.K + Nc.transpose() / R;
  EXPECT_LT((riccati.gain(0) - K_inf).norm() / K_inf.norm(), 1e-6);
  EXPECT_GT((riccati.gain(d.N - 1) - K_inf).norm() / K_inf.norm(), 0.5);
  // S_{N-1} = Dt^2 + rho + lambda (P_N = 0).
  EXPECT_NEAR(riccati.curvature(d.N - 1)(0, 0), R, 1e-15 * R);
}

// Memory is linear in N: K_t, the factor of S_t and the weights, (n m + m^2 + m + p) per sample.
TEST(RiccatiIlc, MemoryIsLinearInTheTrialLength) {
  const ExperimentDesign& d = paper();
  IlcWeights w;
  const RiccatiIlc a(d.closed_loop.A, d.closed_loop.B_ilc, d.closed_loop.C_arm, 1000, w);
  const RiccatiIlc b(d.closed_loop.A, d.closed_loop.B_ilc, d.closed_loop.C_arm, 4000, w);
  EXPECT_EQ(a.memoryBytes(), 1000u * (8 + 1 + 1 + 1) * sizeof(double));
  EXPECT_EQ(b.memoryBytes(), 4 * a.memoryBytes());
}

TEST(RiccatiIlc, RejectsBadInput) {
  const MatrixXd A = 0.5 * MatrixXd::Identity(2, 2), B = MatrixXd::Ones(2, 1),
                 C = MatrixXd::Ones(1, 2);
  IlcWeights w;
  EXPECT_THROW(RiccatiIlc(A, MatrixXd::Ones(3, 1), C, 10, w), std::invalid_argument);
  EXPECT_THROW(RiccatiIlc(A, B, C, 0, w), std::invalid_argument);
  w.lambda = -1.0;
  EXPECT_THROW(RiccatiIlc(A, B, C, 10, w), std::invalid_argument);
  w.lambda = 0.0;
  w.rho = 0.0;
  try {
    RiccatiIlc bad(A, B, C, 10, w);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("wu[0]"), std::string::npos) << e.what();
  }
  w.lambda = 0.1;
  w.we = VectorXd::Ones(9);
  EXPECT_THROW(RiccatiIlc(A, B, C, 10, w), std::invalid_argument);
  w.we = VectorXd::Ones(10);
  w.we(3) = -1.0;
  try {
    RiccatiIlc bad(A, B, C, 10, w);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("we[3]"), std::string::npos) << e.what();
  }
  MatrixXd An = A;
  An(0, 0) = std::nan("");
  w.we.resize(0);
  EXPECT_THROW(RiccatiIlc(An, B, C, 10, w), std::invalid_argument);
}

}  // namespace
}  // namespace flexarm
