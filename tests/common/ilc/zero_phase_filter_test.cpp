#include "ilc/zero_phase_filter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

namespace flexarm {
namespace {

constexpr double kT = 0.016;  // the report's sample time [s]

// The magnitude of the bilinear-transformed Butterworth low-pass of order n and cut-off fc,
// in closed form (e.g. Oppenheim and Schafer, Discrete-Time Signal Processing, sec. 7.2):
// |H|^2 = 1 / (1 + (tan(w/2) / tan(pi fc T))^(2n)). Independent of how the sections are formed.
double butterworthMagnitude(int n, double fc, double w) {
  const double ratio = std::tan(w / 2.0) / std::tan(M_PI * fc * kT);
  return 1.0 / std::sqrt(1.0 + std::pow(ratio, 2.0 * n));
}

// The lifted N x N matrix of an operator on trials, column by column.
template <class Op>
Eigen::MatrixXd lifted(int N, Op op) {
  Eigen::MatrixXd M(N, N);
  for (int j = 0; j < N; ++j) M.col(j) = op(Eigen::VectorXd::Unit(N, j));
  return M;
}

TEST(ButterworthLowPass, MagnitudeIsTheClosedFormAtEveryOrderAndCutOff) {
  for (int n = 1; n <= 8; ++n) {
    for (double fc : {0.5, 2.0, 5.0, 12.0, 30.0}) {
      const auto sections = butterworthLowPass(n, fc, kT);
      EXPECT_EQ(sections.size(), static_cast<std::size_t>((n + 1) / 2));
      for (int i = 0; i < 200; ++i) {
        const double w = M_PI * i / 200.0;  // 0 .. just below Nyquist
        SCOPED_TRACE("n = " + std::to_string(n) + ", fc = " + std::to_string(fc) +
                     ", w = " + std::to_string(w));
        // Tolerance: rounding of a cascade of at most 4 sections, relative.
        const double want = butterworthMagnitude(n, fc, w);
        EXPECT_NEAR(std::abs(frequencyResponse(sections, w)), want, 1e-10 * (1.0 + want));
      }
      // Unit gain at DC, half the power at the cut-off.
      EXPECT_NEAR(std::abs(frequencyResponse(sections, 0.0)), 1.0, 1e-12);
      EXPECT_NEAR(std::abs(frequencyResponse(sections, 2.0 * M_PI * fc * kT)), std::sqrt(0.5),
                  1e-12);
    }
  }
}

TEST(ButterworthLowPass, RefusesWhatIsNoFilterNamingTheValue) {
  const auto message = [](int n, double fc, double T) {
    try {
      butterworthLowPass(n, fc, T);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  EXPECT_NE(message(0, 5.0, kT).find("order must be 1 .. 8, got 0"), std::string::npos);
  EXPECT_NE(message(9, 5.0, kT).find("got 9"), std::string::npos);
  EXPECT_NE(message(2, 31.25, kT).find("cut-off must be in (0, 31.25) Hz, got 31.25"),
            std::string::npos);
  EXPECT_NE(message(2, -1.0, kT).find("got -1"), std::string::npos);
  EXPECT_NE(message(2, 5.0, 0.0).find("sample time must be finite and > 0, got 0"),
            std::string::npos);
}

TEST(ZeroPhaseFilter, IsSymmetricAndItsSpectrumIsTheSquaredMagnitude) {
  const auto sections = butterworthLowPass(3, 4.0, kT);
  const int N = 80;
  const Eigen::MatrixXd F =
      lifted(N, [&](const Eigen::VectorXd& x) { return filterZeroPhase(sections, x); });
  // Symmetric (the header's argument), to rounding.
  EXPECT_LT((F - F.transpose()).norm(), 1e-13 * F.norm());
  // Positive semi-definite, and no gain above 1: eigenvalues in [0, 1] (up to rounding).
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (F + F.transpose()));
  ASSERT_EQ(eig.info(), Eigen::Success);
  EXPECT_GT(eig.eigenvalues().minCoeff(), -1e-12);
  EXPECT_LT(eig.eigenvalues().maxCoeff(), 1.0 + 1e-12);

  // A sine well inside a long trial comes out scaled by |H|^2 and not shifted (zero phase).
  const int L = 4000;
  const double f = 2.0;  // Hz, below the cut-off
  const double w = 2.0 * M_PI * f * kT;
  Eigen::VectorXd x(L);
  for (int t = 0; t < L; ++t) x(t) = std::sin(w * t);
  const Eigen::VectorXd y = filterZeroPhase(sections, x);
  const double gain = std::norm(frequencyResponse(sections, w));
  for (int t = 1000; t < 3000; ++t) EXPECT_NEAR(y(t), gain * x(t), 1e-9) << "t = " << t;
}

// F x is J B J B x exactly (forward, reverse, forward, reverse: the header's definition), in
// place or not; odd and even orders (a first-order section, several sections).
TEST(ZeroPhaseFilter, IsTheForwardFilterRunBothWays) {
  for (int order : {1, 2, 5}) {
    SCOPED_TRACE(order);
    const auto sections = butterworthLowPass(order, 5.0, kT);
    Eigen::VectorXd x(1001);
    for (int t = 0; t < x.size(); ++t) x(t) = std::sin(0.05 * t) + 0.3 * std::cos(1.3 * t);
    Eigen::VectorXd want = filterForward(sections, x);
    want.reverseInPlace();
    want = filterForward(sections, want);
    want.reverseInPlace();
    EXPECT_EQ(filterZeroPhase(sections, x), want);
    Eigen::VectorXd y = x;
    filterZeroPhaseInPlace(sections, y);
    EXPECT_EQ(y, want);
  }
}

TEST(ZeroPhaseFilter, ForwardIsCausalFromRest) {
  const auto sections = butterworthLowPass(4, 6.0, kT);
  const Eigen::MatrixXd B =
      lifted(50, [&](const Eigen::VectorXd& x) { return filterForward(sections, x); });
  // Lower triangular Toeplitz: causal and time-invariant from rest.
  for (int i = 0; i < 50; ++i) {
    for (int j = i + 1; j < 50; ++j) EXPECT_EQ(B(i, j), 0.0);
    for (int j = 1; j <= i; ++j) EXPECT_NEAR(B(i, j), B(i - 1, j - 1), 1e-15);
  }
  // The step response settles at the DC gain 1.
  const Eigen::VectorXd step = filterForward(sections, Eigen::VectorXd::Ones(2000));
  EXPECT_NEAR(step(1999), 1.0, 1e-9);
}

}  // namespace
}  // namespace flexarm
