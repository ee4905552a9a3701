#include "identification/grey_box_pem.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "model/discretize.hpp"
#include "rig_data.hpp"

namespace flexarm {
namespace {

using testing::expectParamsNear;
using testing::kT;
using testing::paperRig;
using testing::rigRecord;
using testing::scaled;

TEST(GreyBoxPem, PackAndUnpackAreInverse) {
  GreyBoxModel m;
  m.params = FlexibleJointParams{};
  m.noise = NoiseRatios{3.0, 0.5};
  m.x0 << -1.0, 0.5, 2.0, -0.25;
  m.input_offset = 0.03;
  for (const PemFocus focus : {PemFocus::kPrediction, PemFocus::kSimulation}) {
    const Eigen::VectorXd z = packGreyBox(m, focus);
    ASSERT_EQ(z.size(), greyBoxParameterCount(focus));
    const GreyBoxModel back = unpackGreyBox(z, focus, m.params, kT);
    EXPECT_NEAR(back.params.Ja, m.params.Ja, 1e-15);
    EXPECT_NEAR(back.params.ktau, m.params.ktau, 1e-15);
    EXPECT_EQ(back.x0, m.x0);
    EXPECT_EQ(back.input_offset, m.input_offset);
    if (focus == PemFocus::kPrediction) {
      EXPECT_NEAR(back.noise.input, 3.0, 1e-14);
      EXPECT_NEAR(back.noise.arm, 0.5, 1e-14);
      EXPECT_TRUE(back.K.isApprox(innovationsGain(m.params, kT, m.noise), 1e-12));
    } else {
      EXPECT_EQ(back.K, Eigen::Vector4d::Zero());
    }
  }
  EXPECT_EQ(greyBoxParameterCount(PemFocus::kPrediction), 12);
  EXPECT_EQ(greyBoxParameterCount(PemFocus::kSimulation), 10);
  EXPECT_THROW(unpackGreyBox(Eigen::VectorXd::Zero(11), PemFocus::kPrediction, m.params, kT),
               std::invalid_argument);
  m.noise.input = kNoiseRatioFloor;
  EXPECT_THROW(packGreyBox(m, PemFocus::kPrediction), std::invalid_argument);
}

// K(theta, eta) is a Kalman predictor gain: Ad - K C is stable for every ratio, and the
// predictor trusts the measurement less (smaller K) as the process noise shrinks.
TEST(GreyBoxPem, InnovationsGainIsAStabilisingKalmanGain) {
  const FlexibleJointParams p{};
  const FlexibleJointModel m = flexibleJointModel(p);
  const DiscreteModel d = c2dZoh(m.A, m.B, kT);
  double previous = 0.0;
  for (const double ratio : {1e3, 1e2, 1.0, 1e-2, 2e-3}) {
    const Eigen::Vector4d K = innovationsGain(p, kT, NoiseRatios{ratio, ratio});
    Eigen::Matrix4d F = d.Ad;
    F.col(2) -= K;
    const Eigen::EigenSolver<Eigen::Matrix4d> eig(F);
    ASSERT_EQ(eig.info(), Eigen::Success);
    EXPECT_LT(eig.eigenvalues().cwiseAbs().maxCoeff(), 1.0) << "ratio " << ratio;
    if (previous > 0.0) {
      EXPECT_LT(K(2), previous) << "ratio " << ratio;
    }
    previous = K(2);
  }
  EXPECT_THROW(innovationsGain(p, kT, NoiseRatios{0.0, 1.0}), std::invalid_argument);
}

TEST(GreyBoxPem, FocusNamesRoundTrip) {
  EXPECT_EQ(parsePemFocus("prediction"), PemFocus::kPrediction);
  EXPECT_EQ(parsePemFocus("simulation"), PemFocus::kSimulation);
  EXPECT_STREQ(pemFocusName(PemFocus::kSimulation), "simulation");
  EXPECT_THROW(parsePemFocus("output_error"), std::invalid_argument);
}

// The Jacobian against central differences, h = 1e-4 on every entry of z, at a model away
// from the data's truth with the noise ratios, x0 and d all non-zero. With h = 1e-4 the
// truncation error O(h^2) and the rounding of the simulated errors, O(1e-16 ||e|| / h) times
// the conditioning of the matrix exponential, stay below 1e-5 of each column's norm (smaller h
// makes the differences worse, not better: rounding dominates).
TEST(GreyBoxPem, JacobianMatchesCentralDifferences) {
  const IdentificationData data = rigRecord(paperRig(true), kT, 800, PrbsSpec{1.0, 0.3, 2});
  GreyBoxModel m;
  m.params = scaled(FlexibleJointParams{}, 1.2);
  m.noise = NoiseRatios{20.0, 5.0};
  m.x0 << 0.01, -0.1, 0.05, 0.2;
  m.input_offset = 0.05;
  for (const PemFocus focus : {PemFocus::kPrediction, PemFocus::kSimulation}) {
    const PredictionErrors a = greyBoxPredictionErrors(m, focus, data, true);
    ASSERT_EQ(a.J.rows(), data.size());
    ASSERT_EQ(a.J.cols(), greyBoxParameterCount(focus));
    const Eigen::VectorXd z = packGreyBox(m, focus);
    for (Eigen::Index j = 0; j < z.size(); ++j) {
      const double h = 1e-4;
      Eigen::VectorXd zp = z, zm = z;
      zp(j) += h;
      zm(j) -= h;
      const Eigen::VectorXd ep =
          greyBoxPredictionErrors(unpackGreyBox(zp, focus, m.params, kT), focus, data, false).eps;
      const Eigen::VectorXd em =
          greyBoxPredictionErrors(unpackGreyBox(zm, focus, m.params, kT), focus, data, false).eps;
      const Eigen::VectorXd fd = (ep - em) / (2.0 * h);
      EXPECT_LE((a.J.col(j) - fd).norm(), 1e-5 * a.J.col(j).norm() + 1e-9)
          << pemFocusName(focus) << ", column " << j;
    }
  }
}

// Noise-free data (the ideal rig: exact ZOH of the same model structure) from a start 50 %
// off: the estimate is the truth to 1e-6, whichever the focus and the start's side.
TEST(GreyBoxPem, RecoversNoiseFreeParametersExactly) {
  const FlexibleJointParams truth{};
  const IdentificationData data = rigRecord(paperRig(false), kT, 3000, PrbsSpec{1.0, 0.3, 1});
  for (const PemFocus focus : {PemFocus::kPrediction, PemFocus::kSimulation}) {
    for (const double start : {1.5, 0.5}) {
      GreyBoxOptions options;
      options.focus = focus;
      const GreyBoxEstimate est = estimateGreyBox(data, scaled(truth, start), options);
      SCOPED_TRACE(std::string(pemFocusName(focus)) + ", start x" + std::to_string(start));
      EXPECT_TRUE(est.converged) << est.status;
      expectParamsNear(est.model.params, truth, 1e-6, 1e-6);
      EXPECT_NEAR(est.model.input_offset, 0.0, 1e-8);
      EXPECT_LT(est.cost, 1e-12 * est.initial_cost);
    }
  }
}

// Another plant than the paper's, so nothing depends on the default values.
TEST(GreyBoxPem, RecoversAnotherNoiseFreePlant) {
  SimulatorSettings s = paperRig(false);
  s.plant.Ja = 0.05;
  s.plant.k = 12.0;
  s.plant.b = 0.03;
  s.plant.f = 0.02;
  s.plant.ktau = 0.3;
  s.plant.Jm = 0.004;
  s.plant.r = 3.0;
  const IdentificationData data = rigRecord(s, 0.01, 4000, PrbsSpec{0.5, 0.2, 9});
  const GreyBoxEstimate est = estimateGreyBox(data, scaled(s.plant, 1.5), GreyBoxOptions{});
  EXPECT_TRUE(est.converged) << est.status;
  expectParamsNear(est.model.params, s.plant, 1e-6, 1e-6);
}

// An input offset on the rig (the amplifier adds d to every command) is estimated as d.
TEST(GreyBoxPem, EstimatesAnInputOffset) {
  const FlexibleJointParams truth{};
  IdentificationData data = rigRecord(paperRig(false), kT, 3000, PrbsSpec{1.0, 0.3, 4});
  // The record was made with u; the rig "really" saw u + 0.05: report u - 0.05 as applied.
  IdentificationData shifted = data;
  shifted.u.array() -= 0.05;
  const GreyBoxEstimate est = estimateGreyBox(shifted, scaled(truth, 1.5), GreyBoxOptions{});
  expectParamsNear(est.model.params, truth, 1e-6, 1e-6);
  EXPECT_NEAR(est.model.input_offset, 0.05, 1e-8);
}

// White measurement noise (std 1e-3 rad) on the ideal rig's theta_m: both model structures
// then hold the truth (no process noise: K at its floor, or K = 0), so each estimate must lie
// within 4 of its standard deviations from the truth, and sigma^2 must estimate the noise
// variance (10 %); focus prediction must find that the disturbance is measurement noise.
TEST(GreyBoxPem, StandardDeviationsDescribeTheEstimationError) {
  const FlexibleJointParams truth{};
  IdentificationData data = rigRecord(paperRig(false), kT, 3125, PrbsSpec{1.0, 0.3, 11});
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 1e-3);
  for (Eigen::Index t = 0; t < data.size(); ++t) data.y(t) += noise(rng);
  for (const PemFocus focus : {PemFocus::kPrediction, PemFocus::kSimulation}) {
    SCOPED_TRACE(pemFocusName(focus));
    GreyBoxOptions options;
    options.focus = focus;
    const GreyBoxEstimate est = estimateGreyBox(data, scaled(truth, 1.5), options);
    EXPECT_TRUE(est.converged) << est.status;
    const FlexibleJointParams& p = est.model.params;
    EXPECT_LT(std::abs(p.Ja - truth.Ja), 4.0 * est.std.Ja) << p.Ja << " +- " << est.std.Ja;
    EXPECT_LT(std::abs(p.k - truth.k), 4.0 * est.std.k) << p.k << " +- " << est.std.k;
    EXPECT_LT(std::abs(p.b - truth.b), 4.0 * est.std.b) << p.b << " +- " << est.std.b;
    EXPECT_LT(std::abs(p.f - truth.f), 4.0 * est.std.f) << p.f << " +- " << est.std.f;
    EXPECT_LT(std::abs(p.ktau - truth.ktau), 4.0 * est.std.ktau)
        << p.ktau << " +- " << est.std.ktau;
    for (const double s : {est.std.Ja, est.std.k, est.std.b, est.std.f, est.std.ktau})
      EXPECT_GT(s, 0.0);
    EXPECT_NEAR(est.noise_variance, 1e-6, 1e-7);
    if (focus == PemFocus::kPrediction) {
      EXPECT_NEAR(est.measurement_noise_std, 1e-3, 1e-4);
      EXPECT_LT(est.input_noise_std, 1e-3 * 0.1);  // sigma_u < 0.1 sigma_v: none to speak of
    }
  }
}

// The rig with quantised encoders and no friction: the only disturbance is the motor
// encoder's rounding, uniform over one count, std 2 pi / 4096 / sqrt(12) = 4.43e-4 rad. The
// estimated measurement noise must be that (5 %) and the prediction errors white.
TEST(GreyBoxPem, FindsTheEncoderRoundingAsMeasurementNoise) {
  SimulatorSettings rig = paperRig(true);
  rig.coulomb_friction = 0.0;
  const IdentificationData data = rigRecord(rig, kT, 3125, PrbsSpec{1.0, 0.3, 1});
  const GreyBoxEstimate est = estimateGreyBox(data, scaled(rig.plant, 1.5), GreyBoxOptions{});
  EXPECT_TRUE(est.converged) << est.status;
  const double rounding = 2.0 * 3.14159265358979323846 / 4096.0 / std::sqrt(12.0);
  EXPECT_NEAR(est.measurement_noise_std / rounding, 1.0, 0.05);
  EXPECT_NEAR(std::sqrt(est.noise_variance) / rounding, 1.0, 0.05);
  expectParamsNear(est.model.params, rig.plant, 0.01, 0.01);
}

// The simulated rig with its default imperfections (quantised encoders, Coulomb friction),
// 100 s of data (the estimation half, 3125 samples), start 50 % off: the targets,
// Ja, k, f, ktau within 5 % and b within 25 %, in both experiment modes.
TEST(GreyBoxPem, MeetsTheTargetsOnTheImperfectRig) {
  const FlexibleJointParams truth{};
  struct Case {
    const char* name;
    double kp;
  };
  for (const Case c : {Case{"open loop", 0.0}, Case{"closed loop, kp = 1", 1.0}}) {
    SCOPED_TRACE(c.name);
    const IdentificationData full =
        rigRecord(paperRig(true), kT, 6250, PrbsSpec{1.0, 0.3, 1}, c.kp);
    const PreparedData data = prepareIdentificationData(full);
    const GreyBoxEstimate est =
        estimateGreyBox(data.estimation, scaled(truth, 1.5), GreyBoxOptions{});
    EXPECT_TRUE(est.converged) << est.status;
    expectParamsNear(est.model.params, truth, 0.05, 0.25);
  }
}

TEST(GreyBoxPem, InvalidInputsAreRefused) {
  IdentificationData data = rigRecord(paperRig(false), kT, 300, PrbsSpec{});
  GreyBoxOptions options;
  IdentificationData short_data = data;
  short_data.u.conservativeResize(20);
  short_data.y.conservativeResize(20);
  EXPECT_THROW(estimateGreyBox(short_data, FlexibleJointParams{}, options), std::invalid_argument);
  FlexibleJointParams bad{};
  bad.k = -1.0;
  EXPECT_THROW(estimateGreyBox(data, bad, options), std::invalid_argument);
  options.max_function_evaluations = 0;
  EXPECT_THROW(estimateGreyBox(data, FlexibleJointParams{}, options), std::invalid_argument);
  options = GreyBoxOptions{};
  options.tolerance = 0.0;
  EXPECT_THROW(estimateGreyBox(data, FlexibleJointParams{}, options), std::invalid_argument);
  IdentificationData mismatched = data;
  mismatched.u.conservativeResize(299);
  EXPECT_THROW(greyBoxPredictionErrors(GreyBoxModel{}, PemFocus::kPrediction, mismatched, false),
               std::invalid_argument);
}

}  // namespace
}  // namespace flexarm
