#include "control/lower_toeplitz.hpp"

#include <gtest/gtest.h>

#include <random>

#include "control/closed_loop.hpp"

namespace flexarm {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

VectorXd randomVector(Eigen::Index n, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  return VectorXd::NullaryExpr(n, [&] { return g(gen); });
}

MatrixXd randomMatrix(Eigen::Index rows, Eigen::Index cols, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  return MatrixXd::NullaryExpr(rows, cols, [&] { return g(gen); });
}

TEST(LowerToeplitz, ColumnIsFoundOnlyForExactlyToeplitzMatrices) {
  const VectorXd h = randomVector(6, 1);
  MatrixXd T = lowerToeplitz(h);
  EXPECT_EQ(lowerToeplitzColumn(T), h);
  EXPECT_EQ(lowerToeplitzColumn(MatrixXd::Identity(3, 3)), VectorXd::Unit(3, 0));
  MatrixXd upper = T;
  upper(1, 4) = 1e-300;  // not lower triangular
  EXPECT_EQ(lowerToeplitzColumn(upper).size(), 0);
  MatrixXd varying = T;
  varying(4, 2) = std::nextafter(T(4, 2), 1e9);  // one diagonal not constant
  EXPECT_EQ(lowerToeplitzColumn(varying).size(), 0);
  EXPECT_EQ(lowerToeplitzColumn(MatrixXd::Zero(3, 4)).size(), 0);
  EXPECT_EQ(lowerToeplitzColumn(MatrixXd(0, 0)).size(), 0);
}

// The FFT products against the dense T: normwise 1e-13 relative (the rounding is of the order
// eps log2 P, P the transform length; measured: 8e-16 at most). Lengths 1, 2, a prime, and the
// report's 375 and a longer trial; h decaying like a closed loop's and a random one.
TEST(LowerToeplitz, ProductsMatchTheDenseMatrix) {
  for (Eigen::Index N : {1, 2, 7, 375, 1000}) {
    SCOPED_TRACE(N);
    VectorXd h = randomVector(N, 2);
    for (Eigen::Index i = 0; i < N; ++i) h(i) *= std::pow(0.99, static_cast<double>(i));
    const MatrixXd T = lowerToeplitz(h);
    const LowerToeplitzProducts ops(h);
    EXPECT_EQ(ops.size(), N);
    EXPECT_GE(ops.transformLength(), 2 * N - 1);
    const MatrixXd X = randomMatrix(N, 3, 3);
    MatrixXd TX = X, TtX = X;
    ops.applyInPlace(TX);
    ops.applyTransposeInPlace(TtX);
    EXPECT_LT((TX - T * X).norm() / (T * X).norm(), 1e-13);
    EXPECT_LT((TtX - T.transpose() * X).norm() / (T.transpose() * X).norm(), 1e-13);

    VectorXd w = randomVector(N, 4).cwiseAbs();
    w.head(N / 3).setZero();  // a windowed error weight
    const MatrixXd want = T.transpose() * w.asDiagonal() * T;
    const MatrixXd G = ops.gram(w);
    EXPECT_LT((G - want).norm() / want.norm(), 1e-13);
    EXPECT_EQ(G, G.transpose());
  }
}

TEST(LowerToeplitz, RefusesBadArguments) {
  const VectorXd empty, not_finite = VectorXd::Constant(3, std::nan(""));
  EXPECT_THROW(LowerToeplitzProducts{empty}, std::invalid_argument);
  EXPECT_THROW(LowerToeplitzProducts{not_finite}, std::invalid_argument);
  const LowerToeplitzProducts ops(VectorXd::Ones(4));
  EXPECT_THROW(ops.gram(VectorXd::Ones(3)), std::invalid_argument);
}

}  // namespace
}  // namespace flexarm
