#include "ilc/heuristic_ilc.hpp"

#include <gtest/gtest.h>

#include <random>
#include <string>
#include "random_vector.hpp"

namespace flexarm {
namespace {

constexpr double kT = 0.016;

// The law written out with lifted matrices built here: F column by column from the filter,
// S_delta as its entries, U(k+1) = F (U + gamma S E).
TEST(HeuristicIlc, UpdateIsTheLiftedFilterOfTheLeadShiftedError) {
  const int N = 120;
  for (int lead : {0, 1, 7}) {
    SCOPED_TRACE("lead " + std::to_string(lead));
    HeuristicIlcSettings s;
    s.gain = 0.7;
    s.lead = lead;
    s.filter_order = 2;
    s.cutoff_hz = 3.0;
    const HeuristicIlc ilc(N, kT, s);
    Eigen::MatrixXd F(N, N);
    for (int j = 0; j < N; ++j)
      F.col(j) = filterZeroPhase(ilc.filter(), Eigen::VectorXd::Unit(N, j));
    Eigen::MatrixXd S = Eigen::MatrixXd::Zero(N, N);
    for (int t = 0; t + lead < N; ++t) S(t, t + lead) = 1.0;
    const Eigen::VectorXd U = randomVector(N, 1), E = randomVector(N, 2);
    const Eigen::VectorXd want = F * (U + s.gain * S * E);
    // Tolerance: rounding of an O(N) recursion against a dense product.
    EXPECT_LT((ilc.update(U, E) - want).norm(), 1e-12 * want.norm());

    // The adjoint: Q = F, R = gamma F S, so Q^T y and R^T y are F^T y and gamma S^T F^T y.
    const Eigen::VectorXd y = randomVector(N, 3);
    Eigen::VectorXd qt, rt;
    ilc.updateAdjoint(y, qt, rt);
    EXPECT_LT((qt - F.transpose() * y).norm(), 1e-12 * y.norm());
    EXPECT_LT((rt - s.gain * S.transpose() * F.transpose() * y).norm(), 1e-12 * y.norm());
  }
}

TEST(HeuristicIlc, WrongLengthsGiveEmptyResults) {
  const HeuristicIlc ilc(50, kT, HeuristicIlcSettings{});
  EXPECT_EQ(ilc.samples(), 50);
  EXPECT_EQ(ilc.update(Eigen::VectorXd::Zero(49), Eigen::VectorXd::Zero(50)).size(), 0);
  EXPECT_EQ(ilc.update(Eigen::VectorXd::Zero(50), Eigen::VectorXd::Zero(51)).size(), 0);
  Eigen::VectorXd qt = Eigen::VectorXd::Ones(3), rt = Eigen::VectorXd::Ones(3);
  ilc.updateAdjoint(Eigen::VectorXd::Zero(10), qt, rt);
  EXPECT_EQ(qt.size(), 0);
  EXPECT_EQ(rt.size(), 0);
  EXPECT_GT(ilc.memoryBytes(), 0u);
}

TEST(HeuristicIlc, RefusesBadSettingsNamingTheValue) {
  const auto message = [](int N, HeuristicIlcSettings s) {
    try {
      HeuristicIlc ilc(N, kT, s);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  HeuristicIlcSettings s;
  EXPECT_NE(message(0, s).find("N must be >= 1, got 0"), std::string::npos);
  s.gain = 0.0;
  EXPECT_NE(message(10, s).find("gain must be finite and > 0, got 0"), std::string::npos);
  s = HeuristicIlcSettings{};
  s.lead = 10;
  EXPECT_NE(message(10, s).find("lead must be 0 .. N - 1 = 9 samples, got 10"), std::string::npos);
  s = HeuristicIlcSettings{};
  s.cutoff_hz = 40.0;
  EXPECT_NE(message(10, s).find("cut-off must be in (0, 31.25) Hz, got 40"), std::string::npos);
}

}  // namespace
}  // namespace flexarm
