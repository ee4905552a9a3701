#include "model/rig_spread.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>
#include <vector>

namespace flexarm {
namespace {

// The five drawn parameters of p, relative to the nominal ones: p_i / nominal_i - 1.
std::vector<double> relative(const FlexibleJointParams& p, const FlexibleJointParams& n) {
  return {p.Ja / n.Ja - 1.0, p.k / n.k - 1.0, p.b / n.b - 1.0, p.f / n.f - 1.0,
          p.ktau / n.ktau - 1.0};
}

TEST(RigSpread, NoSpreadIsTheNominalPlantForEveryRig) {
  const FlexibleJointParams nominal{};
  for (std::uint32_t rig : {0u, 1u, 31u, 4294967295u}) {
    const FlexibleJointParams p = rigPlant(nominal, 0.0, 1, rig);
    EXPECT_EQ(p.Ja, nominal.Ja);
    EXPECT_EQ(p.k, nominal.k);
    EXPECT_EQ(p.b, nominal.b);
    EXPECT_EQ(p.f, nominal.f);
    EXPECT_EQ(p.ktau, nominal.ktau);
    EXPECT_EQ(p.Jm, nominal.Jm);
    EXPECT_EQ(p.r, nominal.r);
  }
}

// Same (seed, rig): the same plant, bit for bit. Another rig or another seed: another plant.
TEST(RigSpread, DeterministicPerSeedAndRig) {
  const FlexibleJointParams nominal{};
  const FlexibleJointParams a = rigPlant(nominal, 0.1, 7, 3);
  const FlexibleJointParams b = rigPlant(nominal, 0.1, 7, 3);
  EXPECT_EQ(relative(a, nominal), relative(b, nominal));
  EXPECT_NE(relative(a, nominal), relative(rigPlant(nominal, 0.1, 7, 4), nominal));
  EXPECT_NE(relative(a, nominal), relative(rigPlant(nominal, 0.1, 8, 3), nominal));
  // The draw does not depend on the spread's size: twice the spread, twice the deviation.
  const std::vector<double> r1 = relative(a, nominal);
  const std::vector<double> r2 = relative(rigPlant(nominal, 0.2, 7, 3), nominal);
  for (std::size_t i = 0; i < r1.size(); ++i) EXPECT_NEAR(r2[i], 2.0 * r1[i], 1e-12) << i;
}

// 1000 rigs at spread 0.1: every parameter within +-0.1 of nominal (the bound is exact, the
// draw is in [-1, 1)); Jm and r never drawn. Uniform on [-1, 1): the mean of 5000 draws has
// std 0.577 / sqrt(5000) = 0.008, so |mean| < 0.04 (5 sigma); the extremes of 1000 draws per
// parameter reach past +-0.98 with probability 1 - 0.99^1000 > 0.9999 each.
TEST(RigSpread, EveryParameterWithinTheSpreadAndSpreadOverIt) {
  const FlexibleJointParams nominal{};
  const double spread = 0.1;
  double sum = 0.0;
  std::vector<double> lo(5, 1.0), hi(5, -1.0);
  std::set<double> distinct_ja;
  for (std::uint32_t rig = 0; rig < 1000; ++rig) {
    const FlexibleJointParams p = rigPlant(nominal, spread, 1, rig);
    EXPECT_EQ(p.Jm, nominal.Jm);
    EXPECT_EQ(p.r, nominal.r);
    const std::vector<double> r = relative(p, nominal);
    for (std::size_t i = 0; i < r.size(); ++i) {
      ASSERT_LE(std::abs(r[i]), spread * (1.0 + 1e-12)) << "rig " << rig << " param " << i;
      const double u = r[i] / spread;
      sum += u;
      lo[i] = std::min(lo[i], u);
      hi[i] = std::max(hi[i], u);
    }
    distinct_ja.insert(p.Ja);
  }
  EXPECT_LT(std::abs(sum / 5000.0), 0.04);
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_LT(lo[i], -0.98) << i;
    EXPECT_GT(hi[i], 0.98) << i;
  }
  EXPECT_EQ(distinct_ja.size(), 1000u) << "two rigs drew the same Ja";
}

TEST(RigSpread, ASpreadOutsideZeroToOneIsRefusedNamingIt) {
  const FlexibleJointParams nominal{};
  for (double bad : {-0.1, 1.0, 2.0, std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity()}) {
    try {
      (void)rigPlant(nominal, bad, 1, 0);
      ADD_FAILURE() << "spread " << bad << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("spread = "), std::string::npos) << e.what();
    }
  }
}

// rigSettings: the drawn plant, seed + rig, spread 0 (drawing again changes nothing), and
// every other setting kept. Rig 0 without spread is the configured rig exactly.
TEST(RigSpread, RigSettingsDrawOnceAndKeepTheRest) {
  SimulatorSettings s;
  s.seed = 41;
  s.spread = 0.05;
  s.accel_noise_std = 0.07;
  s.coulomb_friction = 0.003;
  const SimulatorSettings r5 = rigSettings(s, 5);
  EXPECT_EQ(relative(r5.plant, s.plant), relative(rigPlant(s.plant, 0.05, 41, 5), s.plant));
  EXPECT_EQ(r5.seed, 46u);
  EXPECT_EQ(r5.spread, 0.0);
  EXPECT_EQ(r5.accel_noise_std, 0.07);
  EXPECT_EQ(r5.coulomb_friction, 0.003);
  EXPECT_EQ(r5.imperfections, s.imperfections);
  const SimulatorSettings again = rigSettings(r5, 0);
  EXPECT_EQ(relative(again.plant, r5.plant), std::vector<double>(5, 0.0));

  SimulatorSettings one;
  const SimulatorSettings r0 = rigSettings(one, 0);
  EXPECT_EQ(r0.seed, one.seed);
  EXPECT_EQ(relative(r0.plant, one.plant), std::vector<double>(5, 0.0));
}

}  // namespace
}  // namespace flexarm
