#include "identification/prbs_signal.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace flexarm {
namespace {

TEST(PrbsSignal, SwitchesBetweenTheTwoLevelsStartingHigh) {
  const Eigen::VectorXd u = PrbsSignal::sequence(PrbsSpec{2.5, 0.3, 7}, 1000);
  ASSERT_EQ(u.size(), 1000);
  EXPECT_EQ(u(0), 2.5);
  for (Eigen::Index t = 0; t < u.size(); ++t) EXPECT_EQ(std::abs(u(t)), 2.5) << "t = " << t;
}

TEST(PrbsSignal, SeedDeterminesTheSequenceAndResetReplaysIt) {
  const PrbsSpec spec{1.0, 0.2, 42};
  const Eigen::VectorXd a = PrbsSignal::sequence(spec, 500);
  EXPECT_EQ(a, PrbsSignal::sequence(spec, 500));
  PrbsSpec other = spec;
  other.seed = 43;
  EXPECT_NE(a, PrbsSignal::sequence(other, 500));

  PrbsSignal s(spec);
  for (int i = 0; i < 100; ++i) (void)s.next();
  s.reset();
  for (Eigen::Index t = 0; t < a.size(); ++t) ASSERT_EQ(s.next(), a(t)) << "t = " << t;
}

// The switching events are Bernoulli(p): over n = 200000 samples the switch rate has standard
// deviation sqrt(p (1 - p) / n) ~ 1e-3; the lag-tau autocorrelation of a random telegraph is
// (1 - 2p)^tau. Tolerance 5e-3 is five standard deviations of the rate (fixed seed).
TEST(PrbsSignal, ChangeProbabilitySetsTheSwitchRateAndAutocorrelation) {
  for (const double p : {0.1, 0.3, 0.5}) {
    const Eigen::Index n = 200000;
    const Eigen::VectorXd u = PrbsSignal::sequence(PrbsSpec{1.0, p, 3}, n);
    int switches = 0;
    for (Eigen::Index t = 1; t < n; ++t) switches += u(t) != u(t - 1);
    EXPECT_NEAR(switches / static_cast<double>(n - 1), p, 5e-3) << "p = " << p;
    for (int tau = 1; tau <= 3; ++tau) {
      const double r = u.tail(n - tau).dot(u.head(n - tau)) / static_cast<double>(n - tau);
      EXPECT_NEAR(r, std::pow(1.0 - 2.0 * p, tau), 1e-2) << "p = " << p << ", tau = " << tau;
    }
  }
}

TEST(PrbsSignal, ProbabilityOneAlternatesEverySample) {
  const Eigen::VectorXd u = PrbsSignal::sequence(PrbsSpec{1.0, 1.0, 5}, 6);
  EXPECT_EQ(u, (Eigen::VectorXd(6) << 1, -1, 1, -1, 1, -1).finished());
}

TEST(PrbsSignal, InvalidSpecsAreNamed) {
  auto message = [](const PrbsSpec& spec) {
    try {
      PrbsSignal s(spec);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  EXPECT_NE(message(PrbsSpec{0.0, 0.3, 1}).find("amplitude"), std::string::npos);
  EXPECT_NE(message(PrbsSpec{NAN, 0.3, 1}).find("amplitude"), std::string::npos);
  EXPECT_NE(message(PrbsSpec{1.0, 0.0, 1}).find("change_probability"), std::string::npos);
  EXPECT_NE(message(PrbsSpec{1.0, 1.5, 1}).find("change_probability"), std::string::npos);
  EXPECT_THROW(PrbsSignal::sequence(PrbsSpec{}, -1), std::invalid_argument);
}

}  // namespace
}  // namespace flexarm
