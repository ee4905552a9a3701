#pragma once
/// @file
/// Quadratic-criterion ILC in lifted form, report eqs. (16)-(20):
///   U(k+1) = Q (U(k) + L E(k))
///   Q = (Wu + lambda I + Tu^T We Tu)^{-1} (lambda I + Tu^T We Tu)
///   L = (lambda I + Tu^T We Tu)^{-1} Tu^T We
/// i.e. U(k+1) = argmin_U ||E(k) - Tu (U - U(k))||^2_We + ||U||^2_Wu + lambda ||U - U(k)||^2.
/// We = diag(we), Wu = diag(wu). Q and L come from Cholesky solves, never an explicit inverse.

#include <Eigen/Dense>

namespace flexarm {

struct IlcWeights {
  double lambda = 0.0023713737;    ///< Lagrange multiplier of the step constraint, > 0
  Eigen::VectorXd we;              ///< N error weights >= 0 (empty: all 1)
  Eigen::VectorXd wu;              ///< N input weights >= 0 (empty: all rho)
  double rho = 0.00023713737;      ///< input weight used when wu is empty
};

class LiftedIlc {
 public:
  /// Sizes: Tu N x N (N >= 1), weights of length N or empty.
  /// Throws std::invalid_argument for non-square or non-finite Tu, a weight vector of another
  /// length, a negative or non-finite weight, or lambda <= 0; std::runtime_error when a
  /// Cholesky factorisation fails.
  LiftedIlc(const Eigen::Ref<const Eigen::MatrixXd>& Tu, const IlcWeights& weights);

  int samples() const noexcept { return static_cast<int>(Q_.rows()); }
  const Eigen::MatrixXd& Q() const noexcept { return Q_; }
  const Eigen::MatrixXd& L() const noexcept { return L_; }

  /// U(k+1) = Q (U(k) + L E(k)). Sizes: U and E of length N; returns an empty vector (and
  /// never throws) if they are not.
  Eigen::VectorXd update(const Eigen::Ref<const Eigen::VectorXd>& U,
                         const Eigen::Ref<const Eigen::VectorXd>& E) const;

 private:
  Eigen::MatrixXd Q_;
  Eigen::MatrixXd L_;
};

/// What a design does when it runs against a true plant.
struct IlcPrediction {
  double spectral_radius = 0.0;  ///< rho(Q (I - L Tu_learn)): < 1 means U(k) converges
  double norm2 = 0.0;            ///< ||Q (I - L Tu_learn)||_2: < 1 means monotone in 2-norm
  Eigen::VectorXd max_error;     ///< max|e_k| on the evaluated output, k = 0 .. iterations
  Eigen::VectorXd rms_error;     ///< rms(e_k), k = 0 .. iterations
  Eigen::VectorXd final_input;   ///< U(iterations)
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
