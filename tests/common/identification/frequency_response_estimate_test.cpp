#include "identification/frequency_response_estimate.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <random>
#include <string>

#include "config/experiment_config.hpp"
#include "control/closed_loop.hpp"
#include "identification/model_validation.hpp"
#include "rig_data.hpp"

namespace flexarm {
namespace {

using Eigen::VectorXd;
using testing::kT;

// The estimate of theta_m / u from the record (segments of 512, the differenced angle) against
// the exact response of `plant`: the largest relative error over the bins between 0.5 and
// 15 rad/s whose coherence is >= 0.9, and how many bins that is, printed under `label`.
struct Agreement {
  double worst = 0.0;
  int bins = 0;
};

Agreement agreement(const VectorXd& u, const VectorXd& y, const FlexibleJointParams& plant,
                    const char* label) {
  SpectralOptions o;
  o.segment = 512;
  o.integrating = true;
  const FrequencyResponseEstimate e = estimateFrequencyResponse(u, y, o);
  const Eigen::VectorXcd truth = plantFrequencyResponse(plant, kT, e.w).motor;
  Agreement a;
  for (Eigen::Index i = 0; i < e.w.size(); ++i) {
    if (e.w(i) < 0.5 * kT || e.w(i) > 15.0 * kT || e.coherence(i) < 0.9) continue;
    a.worst = std::max(a.worst, std::abs(e.response(i) / truth(i) - 1.0));
    ++a.bins;
  }
  std::printf("%s: %d coherent bins, worst relative error %.4f\n", label, a.bins, a.worst);
  return a;
}

// A pure one-sample delay, y(t) = u(t - 1), of white noise: P = e^{-iw}, coherence 1. The
// reference is exact; the tolerance (2 %) is the bias of a segment that sees the delay at its
// start (one sample of 1024 out of the window).
TEST(FrequencyResponseEstimate, OneSampleDelayOfWhiteNoise) {
  std::mt19937 rng(3);
  std::normal_distribution<double> g;
  const int n = 20000;
  VectorXd u(n), y(n);
  for (int t = 0; t < n; ++t) u(t) = g(rng);
  y(0) = 0.0;
  y.tail(n - 1) = u.head(n - 1);
  const FrequencyResponseEstimate e = estimateFrequencyResponse(u, y);
  EXPECT_EQ(e.w.size(), 512);
  EXPECT_EQ(e.segments, (n - 1024) / 512 + 1);
  EXPECT_DOUBLE_EQ(e.w(511), 3.14159265358979323846);
  for (Eigen::Index i = 0; i < e.w.size(); ++i) {
    EXPECT_LT(std::abs(e.response(i) - std::polar(1.0, -e.w(i))), 0.02) << "w = " << e.w(i);
    EXPECT_GT(e.coherence(i), 0.99) << "w = " << e.w(i);
  }
}

// The report's plant (paper.yaml's model, T = 0.016 s) under the identification's PRBS
// (+-3 V, p = 0.1, 100 s: 6250 samples), theta_m simulated by the linear model plus white
// measurement noise of 1e-3 rad; segments of 512 samples, the differenced angle
// (options.integrating). Reference: the model's exact C (zI - A)^{-1} B
// (plantFrequencyResponse). Between 0.5 and 15 rad/s, where the coherence is >= 0.9: within
// 5 % (measured 2.9 %, at the lowest bin). Above, towards the arm's antiresonance
// sqrt(k / Ja) = 18.8 rad/s where |P| dips, the relative error grows (11 % at 19.9 rad/s: a
// bin of 0.77 rad/s cannot resolve the notch).
TEST(FrequencyResponseEstimate, PaperPlantUnderThePrbsIsItsModelsResponse) {
  const ExperimentConfig cfg;
  const int n = 6250;
  const VectorXd u = PrbsSignal::sequence(PrbsSpec{3.0, 0.1, 1}, n);
  VectorXd y = simulateMotorAngle(cfg.model, kT, u, 0.0, Eigen::Vector4d::Zero());
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 1e-3);
  for (int t = 0; t < n; ++t) y(t) += g(rng);
  const Agreement a = agreement(u, y, cfg.model, "linear model");
  EXPECT_EQ(a.bins, 19);
  EXPECT_LT(a.worst, 0.05);
}

// The same experiment on the rig simulator with its imperfections (encoder quantisation,
// accelerometer noise, Coulomb friction), recorded as the plant service records it: the
// friction is not linear, so the tolerance is 10 % over the same band (measured in the output
// below).
TEST(FrequencyResponseEstimate, RigSimulatorRecordIsCloseToTheTruePlant) {
  const ExperimentConfig cfg;
  const IdentificationData d = testing::rigRecord(cfg.simulator, kT, 6250, PrbsSpec{3.0, 0.1, 1});
  const Agreement a = agreement(d.u, d.y, cfg.simulator.plant, "rig simulator");
  EXPECT_GE(a.bins, 15);
  EXPECT_LT(a.worst, 0.10);
}

TEST(FrequencyResponseEstimate, RefusesBadInputNamingIt) {
  const VectorXd u = VectorXd::Ones(100);
  const auto message = [](const VectorXd& a, const VectorXd& b, SpectralOptions o) {
    try {
      (void)estimateFrequencyResponse(a, b, o);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  SpectralOptions o;
  o.segment = 64;
  EXPECT_NE(message(u, VectorXd::Ones(99), o).find("u has 100 samples, y 99"), std::string::npos);
  o.segment = 200;
  EXPECT_NE(message(u, u, o).find("segment must be 16 .. 100"), std::string::npos);
  o.segment = 64;
  o.overlap = 0.95;
  EXPECT_NE(message(u, u, o).find("overlap must be in [0, 0.9], got 0.95"), std::string::npos);
  o.overlap = 0.5;
  VectorXd bad = u;
  bad(7) = NAN;
  EXPECT_NE(message(bad, u, o).find("sample 7 is not finite"), std::string::npos);
  // A constant input has no power once detrended.
  EXPECT_NE(message(u, u, o).find("no power"), std::string::npos);
}

}  // namespace
}  // namespace flexarm
