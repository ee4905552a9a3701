#include "ilc/matrix_free_analysis.hpp"

#include <gtest/gtest.h>

#include <random>

#include "config/experiment_config.hpp"
#include "config/experiment_design.hpp"
#include "reference_data.hpp"

namespace flexarm {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using test::referenceData;
using test::relativeError;
using test::vectorOf;

LinearOperator matrixOperator(const MatrixXd& M) {
  return [M](const VectorXd& x) { return VectorXd(M * x); };
}

// Known spectra: a symmetric matrix with eigenvalues 0.1 .. 0.95 (rho = 0.95), and a
// non-normal one whose dominant eigenvalues are the complex pair 0.6 +- 0.7i (|.| = sqrt(0.85)).
// Tolerance 1e-8 relative.
TEST(MatrixFreeAnalysis, SpectralRadiusOfKnownMatrices) {
  std::mt19937 gen(11);
  std::normal_distribution<double> g(0.0, 1.0);
  const int n = 200;
  const MatrixXd X = MatrixXd::NullaryExpr(n, n, [&] { return g(gen); });
  const Eigen::HouseholderQR<MatrixXd> qr(X);
  const MatrixXd Qo = qr.householderQ();
  VectorXd eig = VectorXd::LinSpaced(n, 0.1, 0.95);
  const MatrixXd S = Qo * eig.asDiagonal() * Qo.transpose();
  EXPECT_NEAR(spectralRadiusEstimate(matrixOperator(S), n), 0.95, 1e-8);

  MatrixXd J = MatrixXd::Zero(n, n);  // block diagonal: one rotation-scaling block, the rest real
  J(0, 0) = 0.6;
  J(0, 1) = -0.7;
  J(1, 0) = 0.7;
  J(1, 1) = 0.6;
  for (int i = 2; i < n; ++i) J(i, i) = 0.5 * static_cast<double>(i) / n;
  const MatrixXd T = MatrixXd::Identity(n, n) + 0.05 * X;  // a similarity: non-normal
  const MatrixXd Ns = T * J * T.inverse();
  KrylovOptions o;
  o.dimension = 40;
  EXPECT_NEAR(spectralRadiusEstimate(matrixOperator(Ns), n, o), std::sqrt(0.85), 1e-8);
}

// ||M||_2 of a random matrix against its SVD (Eigen BDCSVD): 1e-8 relative.
TEST(MatrixFreeAnalysis, NormOfARandomMatrix) {
  std::mt19937 gen(5);
  std::normal_distribution<double> g(0.0, 1.0);
  const MatrixXd M = MatrixXd::NullaryExpr(150, 150, [&] { return g(gen); });
  const double want = Eigen::BDCSVD<MatrixXd>(M).singularValues()(0);
  KrylovOptions o;
  o.dimension = 40;
  o.max_restarts = 20;
  EXPECT_NEAR(norm2Estimate(matrixOperator(M), matrixOperator(M.transpose()), 150, o) / want, 1.0,
              1e-8);
}

// The paper's set-up, matrix-free (Riccati updater, simulated channels) against the lifted
// prediction (dense eigenvalues, SVD and products): max|e_k| and rms to 1e-9 relative per
// entry, U(20) to 1e-9 relative in norm (some entries are near zero), the
// reference Octave curve of paper_setup.json cases[0] to 1e-6. The Krylov estimates of rho and
// ||.||_2 sit in a cluster of eigenvalues just below lambda / (lambda + rho); 1e-4 relative.
TEST(MatrixFreeAnalysis, PredictionMatchesTheLiftedOneOnThePaperSetup) {
  ExperimentConfig cfg;
  cfg.ilc.lambda = referenceData()["ilc"]["lambda"].get<double>();
  cfg.ilc.rho = referenceData()["ilc"]["rho"].get<double>();
  const ExperimentDesign lifted = designExperiment(cfg, DesignOptions{/*lifted=*/true});
  const ExperimentDesign free = designExperiment(cfg);
  ASSERT_FALSE(free.lifted);
  ASSERT_EQ(free.arm.Tu.size(), 0) << "no N x N matrix without the lifted option";
  for (bool est : {false, true}) {
    SCOPED_TRACE(est ? "learning on the eq. (10) estimate" : "learning on theta_a");
    const IlcPrediction a = predictNominal(lifted, 20, est);
    const IlcPrediction b = predictNominal(free, 20, est);
    EXPECT_FALSE(a.matrix_free);
    EXPECT_TRUE(b.matrix_free);
    EXPECT_LT(relativeError(b.max_error, a.max_error), 1e-9);
    EXPECT_LT(relativeError(b.rms_error, a.rms_error), 1e-9);
    EXPECT_LT((b.final_input - a.final_input).norm() / a.final_input.norm(), 1e-9);
    EXPECT_NEAR(b.spectral_radius / a.spectral_radius, 1.0, 1e-4);
    EXPECT_NEAR(b.norm2 / a.norm2, 1.0, 1e-4);
  }
  const IlcPrediction p = predictNominal(free, 20, false);
  EXPECT_LT(relativeError(p.max_error, vectorOf(referenceData()["cases"][0]["emax"])), 1e-6);
}

TEST(MatrixFreeAnalysis, RejectsBadArguments) {
  const LinearOperator id = [](const VectorXd& x) { return x; };
  EXPECT_THROW(spectralRadiusEstimate(id, 0), std::invalid_argument);
  KrylovOptions o;
  o.dimension = 0;
  EXPECT_THROW(spectralRadiusEstimate(id, 5, o), std::invalid_argument);
  const LinearOperator wrong = [](const VectorXd& x) { return VectorXd(x.head(x.size() - 1)); };
  EXPECT_THROW(spectralRadiusEstimate(wrong, 5), std::runtime_error);
  EXPECT_NEAR(spectralRadiusEstimate(id, 5), 1.0, 1e-14);  // an invariant subspace at once
}

}  // namespace
}  // namespace flexarm
