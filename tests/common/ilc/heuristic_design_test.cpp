#include "ilc/heuristic_design.hpp"

#include <gtest/gtest.h>

#include <complex>
#include <cstdio>
#include <string>

#include "config/experiment_config.hpp"
#include "config/experiment_design.hpp"
#include "identification/model_validation.hpp"
#include "ilc/frequency_condition.hpp"

namespace flexarm {
namespace {

using Eigen::VectorXcd;
using Eigen::VectorXd;

constexpr double kPi = 3.14159265358979323846;
constexpr double kT = 0.016;

struct Loop {
  ExperimentConfig cfg;
  ExperimentDesign d;
  VectorXd w;
  VectorXcd G;
};

// The report's loop (paper.yaml's defaults) and its G on the design tool's grid.
const Loop& paperLoop() {
  static const Loop l = [] {
    Loop out;
    out.d = designExperiment(out.cfg);
    out.w = logFrequencyGrid(0.05, kPi / kT, 400) * kT;
    const ClosedLoop& cl = out.d.closed_loop;
    out.G = liftedFrequencyResponse(cl.A, cl.B_ilc, cl.C_arm, out.w);
    return out;
  }();
  return l;
}

// The learning bandwidth as the header defines it, computed here from the law's Q and R of
// frequency_condition.hpp: per-trial factor |Q - R G|, final error |(1 - Q) / (1 - Q + R G)|.
double bandwidth(const HeuristicIlcSettings& s, const VectorXcd& G, const VectorXd& w,
                 const HeuristicDesignOptions& o) {
  const LawFrequencyResponse f = heuristicFrequencyResponse(s, kT, w);
  Eigen::Index i = 0;
  for (; i < w.size(); ++i) {
    const std::complex<double> q = f.Q(i), rg = f.R(i) * G(i);
    if (std::abs(q - rg) > o.band_factor || std::abs((1.0 - q) / (1.0 - q + rg)) > o.residual)
      break;
  }
  return i == 0 ? 0.0 : w(i - 1);
}

// The pick meets the margin (checked with frequency_condition.hpp, not the helper's own
// numbers), learns a band at least as wide as the hand-picked defaults (gamma 10, delta 9,
// 5 Hz: on the helper's grid, so never better), and the exact lifted analysis of the report's
// trial agrees that it converges and learns.
TEST(HeuristicDesign, ThePickMeetsTheMarginAndLearnsAtLeastTheDefaultsBand) {
  const Loop& l = paperLoop();
  HeuristicDesignOptions o;
  const HeuristicDesign h = designHeuristic(l.G, l.w, kT, o);
  ASSERT_TRUE(h.found);
  EXPECT_EQ(h.candidates, 13 * 41 * 11);
  const ConvergenceCondition c =
      convergenceCondition(heuristicFrequencyResponse(h.settings, kT, l.w), l.G);
  EXPECT_DOUBLE_EQ(c.max_factor, h.max_factor);
  EXPECT_LE(c.max_factor, 1.0 - o.margin);
  EXPECT_DOUBLE_EQ(bandwidth(h.settings, l.G, l.w, o), h.bandwidth_w);

  const ConvergenceCondition defaults =
      convergenceCondition(heuristicFrequencyResponse(HeuristicIlcSettings{}, kT, l.w), l.G);
  ASSERT_LE(defaults.max_factor, 1.0 - o.margin);  // the defaults are a candidate
  const double defaults_band = bandwidth(HeuristicIlcSettings{}, l.G, l.w, o);
  EXPECT_GE(h.bandwidth_w, defaults_band);
  EXPECT_GT(defaults_band, 0.0);
  std::printf(
      "pick: gain %g, lead %d, cut-off %g Hz: max factor %.4f, bandwidth %.3f Hz "
      "(defaults %.3f Hz)\n",
      h.settings.gain, h.settings.lead, h.settings.cutoff_hz, h.max_factor,
      h.bandwidth_w / (2 * kPi * kT), defaults_band / (2 * kPi * kT));

  ExperimentConfig cfg = l.cfg;
  cfg.ilc.law = IlcLaw::kHeuristic;
  cfg.ilc.heuristic = h.settings;
  const IlcPrediction p = predictNominal(designExperiment(cfg), 20, false);
  EXPECT_LT(p.spectral_radius, 1.0);
  EXPECT_LT(p.max_error(20), 0.05 * p.max_error(0));
}

// A larger margin asks for more: the pick's largest factor stays within it. A margin no law
// on the grid can meet gives no pick, and says how close the grid came.
TEST(HeuristicDesign, MarginsAreKeptOrNoPickIsMade) {
  const Loop& l = paperLoop();
  HeuristicDesignOptions o;
  o.margin = 0.3;
  const HeuristicDesign h = designHeuristic(l.G, l.w, kT, o);
  ASSERT_TRUE(h.found);
  EXPECT_LE(h.max_factor, 0.7);
  o.margin = 0.99;
  const HeuristicDesign none = designHeuristic(l.G, l.w, kT, o);
  EXPECT_FALSE(none.found);
  EXPECT_GT(none.best_max_factor, 0.01);
  EXPECT_LT(none.best_max_factor, 1.0);
}

TEST(HeuristicDesign, RefusesBadOptionsNamingThem) {
  const Loop& l = paperLoop();
  const auto message = [&](HeuristicDesignOptions o) {
    try {
      (void)designHeuristic(l.G, l.w, kT, o);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  HeuristicDesignOptions o;
  o.margin = 1.5;
  EXPECT_NE(message(o).find("margin must be in (0, 1), got 1.5"), std::string::npos);
  o = HeuristicDesignOptions{};
  o.gains = {1.0, -2.0};
  EXPECT_NE(message(o).find("every gain must be finite and > 0, got -2"), std::string::npos);
  o = HeuristicDesignOptions{};
  o.max_lead = -1;
  EXPECT_NE(message(o).find("max_lead must be >= 0, got -1"), std::string::npos);
  o = HeuristicDesignOptions{};
  o.cutoffs_hz = {40.0};  // above the Nyquist frequency 31.25 Hz
  EXPECT_NE(message(o).find("40"), std::string::npos);
  EXPECT_THROW((void)designHeuristic(l.G.head(5), l.w, kT), std::invalid_argument);
}

}  // namespace
}  // namespace flexarm
