#pragma once
/// @file
/// Quadratic-criterion ILC in lifted form, report eqs. (16)-(20):
///   U(k+1) = Q (U(k) + L E(k))
///   Q = (Wu + lambda I + Tu^T We Tu)^{-1} (lambda I + Tu^T We Tu)
///   L = (lambda I + Tu^T We Tu)^{-1} Tu^T We
/// i.e. U(k+1) = argmin_U ||E(k) - Tu (U - U(k))||^2_We + ||U||^2_Wu + lambda ||U - U(k)||^2.
/// We = diag(we), Wu = diag(wu). With A1 = lambda I + Tu^T We Tu and A2 = Wu + A1 (both
/// symmetric positive definite):
///   Q = A2^{-1} (A2 - Wu) = I - A2^{-1} Wu,  L = A1^{-1} Tu^T We,  R = A2^{-1} Tu^T We,
/// from the inverses of A1 and A2 (Cholesky, then control/spd_inverse.hpp: N^3 flops each).
/// When Tu is lower-triangular Toeplitz (every lifted closed loop) and N >= 128, Tu^T We Tu and
/// the products X Tu^T come from FFTs (control/lower_toeplitz.hpp) in O(N^2 log N); any other
/// Tu takes dense products (N^3 and 2 N^3 flops).
/// With lambda = 0, lambda I + Tu^T We Tu is singular in practice (Tu is ill-conditioned) and
/// L does not exist; the minimiser is still defined by Wu + Tu^T We Tu > 0 (every wu > 0):
///   U(k+1) = Q U(k) + R E(k),  R = (Wu + Tu^T We Tu)^{-1} Tu^T We.
/// Cost: 2 N^3 flops to construct with lambda > 0, N^3 with lambda = 0 (Toeplitz Tu); O(N^2)
/// memory and per update. See RiccatiIlc for O(N).

#include <Eigen/Dense>

#include "ilc/ilc_updater.hpp"

namespace flexarm {

class LiftedIlc final : public IlcUpdater {
 public:
  /// Sizes: Tu N x N (N >= 1), weights of length N or empty.
  /// Throws std::invalid_argument for non-square or non-finite Tu, a weight vector of another
  /// length, a negative or non-finite weight, lambda < 0, or lambda = 0 with some wu = 0;
  /// std::runtime_error when a Cholesky factorisation fails (or FFTW cannot plan a transform).
  LiftedIlc(const Eigen::Ref<const Eigen::MatrixXd>& Tu, const IlcWeights& weights);

  int samples() const noexcept override { return static_cast<int>(Q_.rows()); }
  const Eigen::MatrixXd& Q() const noexcept { return Q_; }
  /// L of eq. (20), N x N; 0 x 0 when lambda = 0 (L does not exist then).
  const Eigen::MatrixXd& L() const noexcept { return L_; }
  bool hasL() const noexcept { return L_.size() != 0; }

  /// U(k+1) = Q (U(k) + L E(k)) (lambda > 0) or Q U(k) + R E(k) (lambda = 0). Sizes: U and E
  /// of length N; returns an empty vector (and never throws) if they are not.
  Eigen::VectorXd update(const Eigen::Ref<const Eigen::VectorXd>& U,
                         const Eigen::Ref<const Eigen::VectorXd>& E) const override;

  void updateAdjoint(const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::VectorXd& qt_y,
                     Eigen::VectorXd& rt_y) const override;

  /// Q (I - L Tu_true) = Q - R Tu_true: U(k+1) = G U(k) + R (free response) against a plant
  /// whose lifted input matrix is Tu_true (N x N). Throws std::invalid_argument on its size.
  Eigen::MatrixXd iterationMatrix(const Eigen::Ref<const Eigen::MatrixXd>& Tu_true) const;

  std::size_t memoryBytes() const noexcept override;

 private:
  Eigen::MatrixXd Q_;
  Eigen::MatrixXd L_;  // lambda > 0
  Eigen::MatrixXd R_;  // lambda = 0
};

/// What a design does when it runs against a true plant.
struct IlcPrediction {
  double spectral_radius = 0.0;  ///< rho(Q (I - L Tu_learn)): < 1 means U(k) converges
  double norm2 = 0.0;            ///< ||Q (I - L Tu_learn)||_2: < 1 means monotone in 2-norm
  Eigen::VectorXd max_error;     ///< max|e_k| on the evaluated output, k = 0 .. iterations
  Eigen::VectorXd rms_error;     ///< rms(e_k), k = 0 .. iterations
  Eigen::VectorXd final_input;   ///< U(iterations)
  bool matrix_free = false;      ///< spectral_radius and norm2 are Krylov estimates
                                 ///< (predictIlcMatrixFree), not dense eigen/SVD values
};

/// The channel the learner sees and the one the error is judged on (often the same).
struct IlcPlantChannels {
  Eigen::MatrixXd Tu_learn, Tr_learn;  ///< true plant, output the ILC measures
  Eigen::MatrixXd Tu_eval, Tr_eval;    ///< true plant, output the error is judged on
};

/// Runs the update in the lifted domain from U(0) = 0.
/// ref_in = [r(0) .. r(N-1)], ref_out = [r(1) .. r(N)]: E = ref_out - Tr ref_in - Tu U.
/// Throws std::invalid_argument on size mismatch or iterations < 0; std::runtime_error when
/// the eigenvalue or singular value computation fails.
IlcPrediction predictIlc(const LiftedIlc& ilc, const IlcPlantChannels& plant,
                         const Eigen::Ref<const Eigen::VectorXd>& ref_in,
                         const Eigen::Ref<const Eigen::VectorXd>& ref_out, int iterations);

}  // namespace flexarm
