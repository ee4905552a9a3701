#include "compare_laws/law_comparison.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "config/experiment_design.hpp"
#include "study/estimator_study.hpp"

namespace flexarm::compare {

Convergence judgeConvergence(const Eigen::Ref<const Eigen::VectorXd>& max_error,
                             const Eigen::Ref<const Eigen::VectorXd>& rms_error) {
  if (max_error.size() == 0 || max_error.size() != rms_error.size()) {
    std::ostringstream msg;
    msg << "judgeConvergence: max_error and rms_error need one common length > 0, got "
        << max_error.size() << " and " << rms_error.size();
    throw std::invalid_argument(msg.str());
  }
  const Eigen::Index K = max_error.size() - 1;
  Convergence c;
  c.final_ratio = max_error(K) / max_error(0);
  c.final_rms = rms_error(K);
  if (!max_error.allFinite() || !rms_error.allFinite()) return c;
  c.converged = K > 0 && max_error(K) < max_error(0) && max_error(K) <= 2.0 * max_error.minCoeff();
  if (!c.converged) return c;
  Eigen::Index k = K;
  while (k > 0 && max_error(k - 1) <= 1.1 * max_error(K) && max_error(k - 1) >= 0.9 * max_error(K))
    --k;
  c.iterations_to_converge = static_cast<int>(k);
  return c;
}

ExperimentConfig withDesignModelScaled(const ExperimentConfig& cfg, double scale) {
  if (!std::isfinite(scale) || scale <= 0.0) {
    std::ostringstream msg;
    msg << "compare-laws: a model scale must be finite and > 0, got " << scale;
    throw std::invalid_argument(msg.str());
  }
  ExperimentConfig out = cfg;
  out.model.Ja *= scale;
  out.model.k *= scale;
  return out;
}

namespace {

study::StudyCaseResult runCase(const ExperimentConfig& cfg, int iterations) {
  const ExperimentDesign d = designExperiment(cfg);
  return study::runStudyCase(cfg, d, study::StudyCase{"accelerometer", 0.0, 0.0}, iterations);
}

}  // namespace

LawResult compareLaw(const ExperimentConfig& cfg, IlcLaw law, int iterations,
                     const std::vector<double>& scales) {
  if (iterations < 0) {
    std::ostringstream msg;
    msg << "compare-laws: iterations must be >= 0, got " << iterations;
    throw std::invalid_argument(msg.str());
  }
  ExperimentConfig base = cfg;
  base.ilc.law = law;
  LawResult r;
  r.law = law;
  const study::StudyCaseResult nominal = runCase(base, iterations);
  r.max_error = nominal.max_error;
  r.rms_error = nominal.rms_error;
  r.convergence = judgeConvergence(r.max_error, r.rms_error);
  r.max_abs_u = nominal.max_abs_u;
  r.clamped_learning =
      nominal.clamped.size() > 1 ? nominal.clamped.tail(nominal.clamped.size() - 1).sum() : 0;
  r.trials_used = iterations + 1;
  for (double s : scales) {
    const study::StudyCaseResult c = runCase(withDesignModelScaled(base, s), iterations);
    const Convergence cv = judgeConvergence(c.max_error, c.rms_error);
    r.mismatch.push_back(MismatchPoint{s, cv.final_ratio, cv.converged});
  }
  return r;
}

}  // namespace flexarm::compare
