#pragma once
/// @file
/// The quadratic-criterion ILC update of report eqs. (16)-(20), whatever computes it:
///   U(k+1) = argmin_U ||E(k) - Tu (U - U(k))||^2_We + ||U||^2_Wu + lambda ||U - U(k)||^2
///          = Q U(k) + R E(k),  Q = (Wu + lambda I + Tu^T We Tu)^{-1} (lambda I + Tu^T We Tu),
///                              R = Q L = (Wu + lambda I + Tu^T We Tu)^{-1} Tu^T We.
/// Lifted vectors are stacked sample by sample: U = [u(0); ..; u(N-1)] (N m entries),
/// E = [e(1); ..; e(N)] (N p entries), m inputs and p outputs per sample (1 and 1 for the arm).
/// LiftedIlc forms Q and L (O(N^3) once, O(N^2) per update); RiccatiIlc runs a time-varying
/// Riccati recursion over the trial (O(N n^3) once, O(N n^2) per update). Both give the same
/// U(k+1) up to rounding.

#include <Eigen/Dense>
#include <cstddef>

namespace flexarm {

/// Weights of the criterion. We = diag(we), Wu = diag(wu), both stacked like E and U.
struct IlcWeights {
  double lambda = 0.0023713737;    ///< Lagrange multiplier of the step constraint, >= 0
  Eigen::VectorXd we;              ///< N p error weights >= 0 (empty: all 1)
  Eigen::VectorXd wu;              ///< N m input weights >= 0 (empty: all rho)
  double rho = 0.00023713737;      ///< input weight used when wu is empty
};

class IlcUpdater {
 public:
  virtual ~IlcUpdater() = default;

  virtual int samples() const noexcept = 0;          ///< N
  virtual int inputs() const noexcept { return 1; }   ///< m (entries of u(t))
  virtual int outputs() const noexcept { return 1; }  ///< p (entries of e(t))

  /// U(k+1) = Q U + R E. Sizes: U of length N m, E of length N p; returns an empty vector (and
  /// never throws, except std::bad_alloc) if they are not.
  virtual Eigen::VectorXd update(const Eigen::Ref<const Eigen::VectorXd>& U,
                                 const Eigen::Ref<const Eigen::VectorXd>& E) const = 0;

  /// The adjoint of the update, for matrix-free analysis: Q^T y (length N m) and R^T y
  /// (length N p) for y of length N m. Both outputs are left empty when y has another length.
  virtual void updateAdjoint(const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::VectorXd& qt_y,
                             Eigen::VectorXd& rt_y) const = 0;

  /// Bytes of the matrices and recursions the updater holds.
  virtual std::size_t memoryBytes() const noexcept = 0;
};

}  // namespace flexarm
