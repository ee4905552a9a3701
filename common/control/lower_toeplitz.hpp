#pragma once
/// @file
/// Products with an N x N lower-triangular Toeplitz matrix T(i, j) = h(i - j) (i >= j, else 0),
/// the lifted Tu of closed_loop.hpp, without forming it: T x is the causal convolution h * x
/// truncated to N samples, T^T y the correlation sum_{i >= j} h(i - j) y(i). Both are computed
/// by FFT (FFTW, real transforms of length P >= 2N - 1, so that the circular products equal the
/// linear ones): O(N log N) per vector instead of O(N^2), O(N^2 log N) for T^T diag(w) T.
/// The rounding error of an entry is of the order eps log2(P) ||h||_2 ||x||_2 (normwise, like a
/// dense product's), not relative to the entry itself.

#include <Eigen/Dense>

namespace flexarm {

/// h = M(:, 0) when M (N x N, N >= 1) is exactly lower-triangular Toeplitz (M(i, j) = M(i - j, 0)
/// for i >= j and 0 above the diagonal); an empty vector otherwise. O(N^2), no allocation of
/// N x N.
Eigen::VectorXd lowerToeplitzColumn(const Eigen::Ref<const Eigen::MatrixXd>& M);

class LowerToeplitzProducts {
 public:
  /// h: the first column, N >= 1 finite entries. Throws std::invalid_argument when h is empty
  /// or not finite, std::runtime_error when FFTW cannot plan the transforms.
  explicit LowerToeplitzProducts(const Eigen::Ref<const Eigen::VectorXd>& h);
  ~LowerToeplitzProducts();
  LowerToeplitzProducts(const LowerToeplitzProducts&) = delete;
  LowerToeplitzProducts& operator=(const LowerToeplitzProducts&) = delete;

  Eigen::Index size() const noexcept { return N_; }
  Eigen::Index transformLength() const noexcept { return P_; }

  /// X <- T X, column by column. Sizes: X N x k (k >= 0); aborts (assert) on another row count.
  /// Const and safe to call from several threads at once.
  void applyInPlace(Eigen::Ref<Eigen::MatrixXd> X) const;

  /// X <- T^T X, column by column, as applyInPlace.
  void applyTransposeInPlace(Eigen::Ref<Eigen::MatrixXd> X) const;

  /// T^T diag(w) T (N x N, symmetric: its lower triangle computed, the upper one mirrored).
  /// w: N entries. Throws std::invalid_argument on another length.
  Eigen::MatrixXd gram(const Eigen::Ref<const Eigen::VectorXd>& w) const;

 private:
  struct Plans;
  // Which product a column gets: the spectrum of h or its conjugate (the correlation).
  void transformColumns(Eigen::Ref<Eigen::MatrixXd> X, bool conjugate) const;

  Eigen::Index N_ = 0, P_ = 0;
  Eigen::VectorXd h_;
  Eigen::VectorXcd H_;  // DFT of h zero-padded to P, divided by P (bins 0 .. P / 2)
  Plans* plans_ = nullptr;
};

}  // namespace flexarm
