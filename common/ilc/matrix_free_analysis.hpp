#pragma once
/// @file
/// What an ILC design does against a true plant, without N x N matrices: the iteration
/// operator G = Q (I - L Tu_true) = Q - R Tu_true (U(k+1) = G U(k) + R (free response)) is
/// applied as
///   G x   = update(x, -Tu_true x)                      (E of the input x alone)
///   G^T y = Q^T y - Tu_true^T (R^T y)                  (IlcUpdater::updateAdjoint)
/// with Tu_true x and Tu_true^T y as forward and reverse-time simulations (TrialChannel).
/// rho(G) is estimated by restarted Arnoldi (the largest Ritz value in modulus), ||G||_2 by
/// restarted Lanczos on G^T G. Both are estimates from below that converge to the value; the
/// predicted errors are exact (up to rounding): the update and the simulations are the lifted
/// products. O(N n^2) per product, O(N k) memory for a Krylov space of dimension k.

#include <Eigen/Dense>
#include <functional>

#include "ilc/ilc_updater.hpp"
#include "ilc/lifted_ilc.hpp"
#include "ilc/trial_channel.hpp"

namespace flexarm {

/// y = Op x for vectors of one length.
using LinearOperator = std::function<Eigen::VectorXd(const Eigen::VectorXd&)>;

struct KrylovOptions {
  int dimension = 20;       ///< Krylov space per cycle (capped at the operator's size)
  int max_restarts = 4;     ///< cycles after the first
  double tolerance = 1e-9;  ///< stop when the estimate changes by less than this, relative
  unsigned seed = 1;        ///< the (deterministic) start vector
};

/// The largest |eigenvalue| of the n x n operator `op`, by Arnoldi with explicit restarts on
/// the dominant Ritz vector. Throws std::invalid_argument for n < 1 or bad options,
/// std::runtime_error when the Hessenberg eigenvalues do not converge or `op` returns a
/// vector of another length or non-finite values.
double spectralRadiusEstimate(const LinearOperator& op, Eigen::Index n,
                              const KrylovOptions& options = {});

/// ||op||_2 = sqrt(largest eigenvalue of op^T op), `op_t` applying op^T. Throws as above.
double norm2Estimate(const LinearOperator& op, const LinearOperator& op_t, Eigen::Index n,
                     const KrylovOptions& options = {});

struct MatrixFreeOptions {
  bool spectral_radius = true;  ///< estimate rho(G) (else left 0)
  bool norm2 = true;            ///< estimate ||G||_2 (else left 0)
  KrylovOptions krylov;
};

/// predictIlc of lifted_ilc.hpp without forming matrices: U(0) = 0, E = ref_out - Tr ref_in -
/// Tu U on the `learn` channel, errors judged on `eval`. Both channels must have one input and
/// one output and N = ilc.samples() samples; ref_in = r(0 .. N-1), ref_out = r(1 .. N).
/// Throws std::invalid_argument on size mismatch or iterations < 0, std::runtime_error as the
/// estimates do.
IlcPrediction predictIlcMatrixFree(const IlcUpdater& ilc, const TrialChannel& learn,
                                   const TrialChannel& eval,
                                   const Eigen::Ref<const Eigen::VectorXd>& ref_in,
                                   const Eigen::Ref<const Eigen::VectorXd>& ref_out,
                                   int iterations, const MatrixFreeOptions& options = {});

}  // namespace flexarm
