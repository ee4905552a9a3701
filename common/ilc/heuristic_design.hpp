#pragma once
/// @file
/// A design helper for the heuristic law (heuristic_ilc.hpp): it picks the gain gamma, the lead
/// delta and the Q filter's cut-off from a model's lifted frequency response G (for instance
/// the identified model's, frequency_condition.hpp) so that the frequency-domain condition
///   |Q(e^{iw}) (1 - gamma e^{iw delta} G(e^{iw}))| <= 1 - margin   at every w of the grid
/// holds, and among those the candidate that learns the widest band. With the model as the
/// plant an error component at w shrinks by the factor |Q (1 - L G)| per trial, towards
///   E_inf / E_0 = (1 - Q) / (1 - Q + Q L G)   (from U_inf = Q (U_inf + L E_inf)),
/// which is 0 where Q = 1 and 1 where Q = 0 (nothing is learnt above the cut-off). The
/// learning bandwidth is the highest frequency below which, at every w, the error shrinks by
/// at least band_factor per trial and ends below `residual` of where it started. Ties: the
/// smaller largest factor.
///
/// A grid search over options.gains x leads 0 .. options.max_lead x options.cutoffs_hz, with
/// the filter order fixed: O(gains x leads x cutoffs x frequencies), about 6e6 complex products
/// with the defaults (milliseconds). The margin holds on the grid of w given; the response
/// between grid points is smooth for the rig's loop (no resonance narrower than the grid).

#include <vector>

#include <Eigen/Dense>

#include "ilc/heuristic_ilc.hpp"

namespace flexarm {

struct HeuristicDesignOptions {
  double margin = 0.1;       ///< in (0, 1): the largest factor allowed is 1 - margin
  double band_factor = 0.5;  ///< in (0, 1): the per-trial factor inside the learning band
  double residual = 0.1;     ///< in (0, 1): |E_inf / E_0| inside the learning band
  int filter_order = 2;      ///< of the Butterworth Q filter, 1 .. 8
  int max_lead = 40;         ///< leads 0 .. max_lead samples are tried (>= 0)
  std::vector<double> gains = {0.5, 1, 2, 3, 5, 7, 10, 14, 20, 30, 50, 70, 100};  ///< > 0
  std::vector<double> cutoffs_hz = {1, 1.5, 2, 3, 4, 5, 6, 8, 10, 12, 15};        ///< (0, 1/(2T))
};

struct HeuristicDesign {
  bool found = false;             ///< some candidate meets the margin
  HeuristicIlcSettings settings;  ///< the pick (defaults when not found)
  double max_factor = 0.0;        ///< its largest |Q(1 - L G)| on the grid
  double max_factor_at_w = 0.0;   ///< where [rad, normalised]
  double bandwidth_w = 0.0;       ///< its learning bandwidth [rad, normalised]
  double best_max_factor = 0.0;   ///< when not found: the smallest largest factor seen
  int candidates = 0;             ///< combinations evaluated
};

/// Picks the heuristic law for a loop with lifted response G at the normalised frequencies w
/// (ascending, in (0, pi]) and sample time T [s]. Throws std::invalid_argument naming the
/// option and its value (margin, band_factor or residual outside (0, 1), an empty or non-positive
/// gain list, max_lead < 0, a cut-off outside (0, 1 / (2 T)), a bad order), or when G and w differ
/// in length, are empty, or w is not ascending in (0, pi].
HeuristicDesign designHeuristic(const Eigen::Ref<const Eigen::VectorXcd>& G,
                                const Eigen::Ref<const Eigen::VectorXd>& w, double sample_time,
                                const HeuristicDesignOptions& options = {});

}  // namespace flexarm
