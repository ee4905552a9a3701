#include "control/spd_inverse.hpp"

#include <algorithm>
#include <cassert>

namespace flexarm {
namespace {

using Eigen::Index;
using Eigen::Lower;
using Eigen::MatrixXd;

constexpr Index kLeaf = 64;  // below this, the recursion ends in Eigen's own kernels

// n1 of the split n = n1 + n2, a multiple of kLeaf so that the leaves are full blocks.
Index split(Index n) { return std::max<Index>(kLeaf, (n / 2 + kLeaf - 1) / kLeaf * kLeaf); }

// The product block of one level, n2 x n1 (n1 = split(n)), in one buffer for the whole
// recursion: n2 n1 <= (m / 2) (m / 2 + kLeaf) for every size m <= n.
Eigen::Map<MatrixXd> scratch(double* work, Index n) {
  const Index n1 = split(n);
  return Eigen::Map<MatrixXd>(work, n - n1, n1);
}

// L (lower) <- L^{-1}:  [L11 0; L21 L22]^{-1} = [Z11 0; -Z22 L21 Z11  Z22],  Zii = Lii^{-1}.
void invertLower(Eigen::Ref<MatrixXd> L, double* work) {
  const Index n = L.rows();
  if (n <= kLeaf) {
    MatrixXd Z = MatrixXd::Identity(n, n);
    L.triangularView<Lower>().solveInPlace(Z);
    L.triangularView<Lower>() = Z;
    return;
  }
  const Index n1 = split(n), n2 = n - n1;
  invertLower(L.topLeftCorner(n1, n1), work);
  Eigen::Map<MatrixXd> T = scratch(work, n);
  T.noalias() = L.bottomLeftCorner(n2, n1) * L.topLeftCorner(n1, n1).triangularView<Lower>();
  L.bottomRightCorner(n2, n2).triangularView<Lower>().solveInPlace(T);  // L22^{-1} L21 Z11
  L.bottomLeftCorner(n2, n1) = -T;
  invertLower(L.bottomRightCorner(n2, n2), work);
}

// Z (lower) <- lower triangle of Z^T Z:
//   [Z11 0; Z21 Z22]^T [..] = [Z11'Z11 + Z21'Z21  .; Z22'Z21  Z22'Z22].
void lowerGram(Eigen::Ref<MatrixXd> Z, double* work) {
  const Index n = Z.rows();
  if (n <= kLeaf) {
    const MatrixXd T = Z.triangularView<Lower>();
    const MatrixXd G = T.transpose() * T;
    Z.triangularView<Lower>() = G;
    return;
  }
  const Index n1 = split(n), n2 = n - n1;
  lowerGram(Z.topLeftCorner(n1, n1), work);
  Z.topLeftCorner(n1, n1).selfadjointView<Lower>().rankUpdate(Z.bottomLeftCorner(n2, n1).adjoint());
  Eigen::Map<MatrixXd> T = scratch(work, n);
  T.noalias() =
      Z.bottomRightCorner(n2, n2).triangularView<Lower>().transpose() * Z.bottomLeftCorner(n2, n1);
  Z.bottomLeftCorner(n2, n1) = T;
  lowerGram(Z.bottomRightCorner(n2, n2), work);
}

}  // namespace

Eigen::ComputationInfo invertSpdInPlace(Eigen::Ref<MatrixXd> A) {
  assert(A.rows() == A.cols());
  Eigen::LLT<Eigen::Ref<MatrixXd>> llt(A);  // in place: A's lower triangle becomes L
  if (llt.info() != Eigen::Success) return llt.info();
  const Index n = A.rows();
  Eigen::VectorXd work((n / 2 + 1) * (n / 2 + kLeaf));
  invertLower(A, work.data());  // L^{-1}
  lowerGram(A, work.data());    // L^{-T} L^{-1} = A^{-1}
  mirrorLowerTriangle(A);
  return Eigen::Success;
}

void mirrorLowerTriangle(Eigen::Ref<MatrixXd> A) {
  assert(A.rows() == A.cols());
  const Index N = A.rows(), b = 64;  // tiles that stay in cache while they are transposed
  for (Index j0 = 0; j0 < N; j0 += b) {
    const Index j1 = std::min(N, j0 + b);
    for (Index i0 = j0; i0 < N; i0 += b) {
      const Index i1 = std::min(N, i0 + b);
      for (Index j = j0; j < j1; ++j)
        for (Index i = std::max(i0, j + 1); i < i1; ++i) A(j, i) = A(i, j);
    }
  }
}

}  // namespace flexarm
