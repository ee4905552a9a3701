#include "ilc/trial_channel.hpp"

#include <gtest/gtest.h>

#include <random>

#include "config/experiment_config.hpp"
#include "control/closed_loop.hpp"
#include "control/lqg.hpp"

namespace flexarm {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

double relDiff(const VectorXd& a, const VectorXd& b) { return (a - b).norm() / b.norm(); }

// The operators against the lifted matrices of liftClosedLoop (the tested lowerToeplitz of the
// impulse response) on the report's closed loop: 1e-12 relative (measured: about 1e-15).
TEST(TrialChannel, ProductsEqualTheLiftedMatrices) {
  const ExperimentConfig cfg;
  const LqgDesign lqg = designLqg(cfg.model, cfg.sample_time, cfg.lqg);
  const ClosedLoop cl = composeClosedLoop(cfg.model, cfg.sample_time, lqg);
  const int N = 300;
  const Eigen::RowVectorXd row = accelerometerEstimateRow(cl, 5.0, 0.0991 / 35.1);
  for (const Eigen::RowVectorXd& C : {Eigen::RowVectorXd(cl.C_arm), row}) {
    const LiftedChannel lifted = liftClosedLoop(cl, C, N);
    const TrialChannel ch = TrialChannel::fromClosedLoop(cl, C, N);
    VectorXd x(N), y(N);
    for (int t = 0; t < N; ++t) {
      x(t) = std::sin(0.05 * t) + 0.1 * std::cos(1.3 * t);
      y(t) = std::cos(0.02 * t) - 0.3 * std::sin(0.9 * t);
    }
    EXPECT_LT(relDiff(ch.applyTu(x), lifted.Tu * x), 1e-12);
    EXPECT_LT(relDiff(ch.applyTuTranspose(y), lifted.Tu.transpose() * y), 1e-12);
    EXPECT_LT(relDiff(ch.applyTr(x), lifted.Tr * x), 1e-12);
    // And the time-domain simulation of the closed loop: Y = Tr R + Tu U.
    EXPECT_LT(relDiff(ch.applyTr(y) + ch.applyTu(x), simulateClosedLoop(cl, C, y, x)), 1e-12);
  }
}

// A MIMO channel (n = 4, m = 2, p = 3): the adjoint is the transpose, <Tu x, y> = <x, Tu^T y>
// (to rounding, 1e-12 relative), and Tu x matches the block lifted matrix.
TEST(TrialChannel, MimoAdjointIsTheTranspose) {
  std::mt19937 gen(3);
  std::normal_distribution<double> g(0.0, 1.0);
  const int n = 4, m = 2, p = 3, N = 30;
  MatrixXd A = MatrixXd::NullaryExpr(n, n, [&] { return g(gen); });
  A *= 0.8 / Eigen::EigenSolver<MatrixXd>(A).eigenvalues().cwiseAbs().maxCoeff();
  const MatrixXd B = MatrixXd::NullaryExpr(n, m, [&] { return g(gen); });
  const MatrixXd C = MatrixXd::NullaryExpr(p, n, [&] { return g(gen); });
  const TrialChannel ch(A, B, MatrixXd(n, 0), C, N);
  MatrixXd Tu = MatrixXd::Zero(N * p, N * m);
  MatrixXd Ak = A;  // block (i, j) = C A^{i-j} B: y(i+1) from u(j), i >= j
  Ak.setIdentity();
  for (int lag = 0; lag < N; ++lag) {
    for (int i = lag; i < N; ++i) Tu.block(i * p, (i - lag) * m, p, m) = C * Ak * B;
    Ak = A * Ak;
  }
  const VectorXd x = VectorXd::NullaryExpr(N * m, [&] { return g(gen); });
  const VectorXd y = VectorXd::NullaryExpr(N * p, [&] { return g(gen); });
  EXPECT_LT(relDiff(ch.applyTu(x), Tu * x), 1e-12);
  EXPECT_LT(relDiff(ch.applyTuTranspose(y), Tu.transpose() * y), 1e-12);
  const double lhs = ch.applyTu(x).dot(y), rhs = x.dot(ch.applyTuTranspose(y));
  EXPECT_NEAR(lhs, rhs, 1e-12 * std::abs(rhs));
  EXPECT_EQ(ch.applyTr(x).size(), 0) << "no reference input";
}

TEST(TrialChannel, RejectsBadSizes) {
  const MatrixXd A = MatrixXd::Identity(3, 3);
  EXPECT_THROW(TrialChannel(A, MatrixXd::Ones(2, 1), MatrixXd(3, 0), MatrixXd::Ones(1, 3), 5),
               std::invalid_argument);
  EXPECT_THROW(TrialChannel(A, MatrixXd::Ones(3, 1), MatrixXd(3, 0), MatrixXd::Ones(1, 2), 5),
               std::invalid_argument);
  EXPECT_THROW(TrialChannel(A, MatrixXd::Ones(3, 1), MatrixXd(3, 0), MatrixXd::Ones(1, 3), 0),
               std::invalid_argument);
  const TrialChannel ch(A, MatrixXd::Ones(3, 1), MatrixXd::Ones(3, 1), MatrixXd::Ones(1, 3), 5);
  EXPECT_EQ(ch.applyTu(VectorXd::Ones(4)).size(), 0);
  EXPECT_EQ(ch.applyTuTranspose(VectorXd::Ones(6)).size(), 0);
}

}  // namespace
}  // namespace flexarm
