#include "control/spd_inverse.hpp"

#include <gtest/gtest.h>

#include <random>

namespace flexarm {
namespace {

using Eigen::MatrixXd;

MatrixXd randomSpd(Eigen::Index n, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  const MatrixXd X = MatrixXd::NullaryExpr(n, n, [&] { return g(gen); });
  MatrixXd A = X * X.transpose() / static_cast<double>(n);
  A.diagonal().array() += 0.1;
  return A;
}

// Residual ||A X - I||_F / sqrt(n) < 1e-12 and X within 1e-12 (relative, Frobenius) of Eigen's
// LLT solve of A X = I (cond(A) here 1 .. 1e3; measured: 4e-15 and 7e-16 at most); X exactly
// symmetric. Sizes around the recursion's leaf (64) and its splits.
TEST(SpdInverse, InverseHasASmallResidual) {
  for (Eigen::Index n : {1, 2, 5, 63, 64, 65, 129, 130, 300, 700}) {
    SCOPED_TRACE(n);
    const MatrixXd A = randomSpd(n, static_cast<unsigned>(n));
    MatrixXd X = A;
    ASSERT_EQ(invertSpdInPlace(X), Eigen::Success);
    EXPECT_EQ(X, X.transpose());
    const double residual = (A * X - MatrixXd::Identity(n, n)).norm() / std::sqrt(double(n));
    EXPECT_LT(residual, 1e-12);
    const MatrixXd want = A.llt().solve(MatrixXd::Identity(n, n));
    EXPECT_LT((X - want).norm() / want.norm(), 1e-12);
  }
}

TEST(SpdInverse, ReadsOnlyTheLowerTriangle) {
  const MatrixXd A = randomSpd(100, 9);
  MatrixXd lower = A;
  lower.triangularView<Eigen::StrictlyUpper>().setConstant(1e300);
  MatrixXd X = A;
  ASSERT_EQ(invertSpdInPlace(X), Eigen::Success);
  ASSERT_EQ(invertSpdInPlace(lower), Eigen::Success);
  EXPECT_EQ(lower, X);
}

TEST(SpdInverse, IndefiniteMatrixIsReported) {
  MatrixXd A = randomSpd(80, 3);
  A(70, 70) = -1.0;
  EXPECT_EQ(invertSpdInPlace(A), Eigen::NumericalIssue);
}

TEST(SpdInverse, MirrorCopiesTheLowerTriangle) {
  MatrixXd A = MatrixXd::Random(150, 150);
  const MatrixXd lower = A.triangularView<Eigen::Lower>();
  mirrorLowerTriangle(A);
  EXPECT_EQ(A, A.transpose());
  EXPECT_EQ(MatrixXd(A.triangularView<Eigen::Lower>()), lower);
}

}  // namespace
}  // namespace flexarm
