#include "ilc/heuristic_design.hpp"

#include <cmath>
#include <complex>
#include <sstream>
#include <stdexcept>

#include "ilc/zero_phase_filter.hpp"

namespace flexarm {

namespace {

constexpr double kPi = 3.14159265358979323846;

void check(const Eigen::Ref<const Eigen::VectorXcd>& G, const Eigen::Ref<const Eigen::VectorXd>& w,
           double T, const HeuristicDesignOptions& o) {
  std::ostringstream msg;
  const auto open01 = [](double v) { return std::isfinite(v) && v > 0.0 && v < 1.0; };
  if (G.size() == 0 || G.size() != w.size()) {
    msg << "designHeuristic: G and w need one common length > 0, got " << G.size() << " and "
        << w.size();
  } else if (!open01(o.margin)) {
    msg << "designHeuristic: margin must be in (0, 1), got " << o.margin;
  } else if (!open01(o.band_factor)) {
    msg << "designHeuristic: band_factor must be in (0, 1), got " << o.band_factor;
  } else if (!open01(o.residual)) {
    msg << "designHeuristic: residual must be in (0, 1), got " << o.residual;
  } else if (o.max_lead < 0) {
    msg << "designHeuristic: max_lead must be >= 0, got " << o.max_lead;
  } else if (o.gains.empty() || o.cutoffs_hz.empty()) {
    msg << "designHeuristic: the gain and cut-off lists must not be empty (got " << o.gains.size()
        << " gains, " << o.cutoffs_hz.size() << " cut-offs)";
  } else if (!(w(0) > 0.0) || !(w(w.size() - 1) <= kPi) || !w.allFinite()) {
    msg << "designHeuristic: w must lie in (0, pi], got " << w(0) << " .. " << w(w.size() - 1);
  } else if (!G.allFinite()) {
    msg << "designHeuristic: G has non-finite entries";
  }
  for (Eigen::Index i = 1; msg.str().empty() && i < w.size(); ++i) {
    if (!(w(i) > w(i - 1))) msg << "designHeuristic: w must ascend, w(" << i << ") = " << w(i);
  }
  for (double g : o.gains) {
    if (msg.str().empty() && !(std::isfinite(g) && g > 0.0))
      msg << "designHeuristic: every gain must be finite and > 0, got " << g;
  }
  if (!msg.str().empty()) throw std::invalid_argument(msg.str());
  for (double fc : o.cutoffs_hz) (void)butterworthLowPass(o.filter_order, fc, T);  // throws
}

}  // namespace

HeuristicDesign designHeuristic(const Eigen::Ref<const Eigen::VectorXcd>& G,
                                const Eigen::Ref<const Eigen::VectorXd>& w, double T,
                                const HeuristicDesignOptions& o) {
  check(G, w, T, o);
  const Eigen::Index n = w.size();
  HeuristicDesign best;
  best.best_max_factor = INFINITY;
  Eigen::VectorXd q(n), factor(n);
  Eigen::VectorXcd led(n);
  for (double fc : o.cutoffs_hz) {
    const std::vector<FilterSection> f = butterworthLowPass(o.filter_order, fc, T);
    for (Eigen::Index i = 0; i < n; ++i) q(i) = std::norm(frequencyResponse(f, w(i)));
    for (int lead = 0; lead <= o.max_lead; ++lead) {
      for (Eigen::Index i = 0; i < n; ++i) led(i) = std::polar(1.0, w(i) * lead) * G(i);
      for (double gain : o.gains) {
        ++best.candidates;
        for (Eigen::Index i = 0; i < n; ++i) factor(i) = q(i) * std::abs(1.0 - gain * led(i));
        Eigen::Index at = 0;
        const double worst = factor.maxCoeff(&at);
        if (worst < best.best_max_factor) best.best_max_factor = worst;
        if (worst > 1.0 - o.margin) continue;
        Eigen::Index band = 0;  // the first frequency outside the learning band
        while (band < n && factor(band) <= o.band_factor &&
               std::abs((1.0 - q(band)) / (1.0 - q(band) + q(band) * gain * led(band))) <=
                   o.residual)
          ++band;
        const double bandwidth = band == 0 ? 0.0 : w(band - 1);
        const bool better = !best.found || bandwidth > best.bandwidth_w ||
                            (bandwidth == best.bandwidth_w && worst < best.max_factor);
        if (!better) continue;
        best.found = true;
        best.settings.gain = gain;
        best.settings.lead = lead;
        best.settings.filter_order = o.filter_order;
        best.settings.cutoff_hz = fc;
        best.max_factor = worst;
        best.max_factor_at_w = w(at);
        best.bandwidth_w = bandwidth;
      }
    }
  }
  return best;
}

}  // namespace flexarm
