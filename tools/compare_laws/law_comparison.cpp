#include "compare_laws/law_comparison.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "config/experiment_design.hpp"
#include "identification/model_validation.hpp"
#include "ilc/frequency_condition.hpp"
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

struct Case {
  study::StudyCaseResult run;
  bool has_verdict = false;
  ConvergenceCondition verdict;
};

Case runCase(const ExperimentConfig& cfg, int iterations) {
  const ExperimentDesign d = designExperiment(cfg);
  Case c;
  c.run = study::runStudyCase(cfg, d, study::StudyCase{"accelerometer", 0.0, 0.0}, iterations);
  if (d.updater) {
    const double T = cfg.sample_time;
    const Eigen::VectorXd w = logFrequencyGrid(0.05, 3.14159265358979323846 / T, 400) * T;
    const ClosedLoop& cl = d.closed_loop;
    const Eigen::VectorXcd G = liftedFrequencyResponse(cl.A, cl.B_ilc, cl.C_arm, w);
    const ClosedLoop truth = composeClosedLoop(cfg.simulator.plant, T, d.lqg);
    const Eigen::VectorXcd Gt = liftedFrequencyResponse(truth.A, truth.B_ilc, truth.C_arm, w);
    c.verdict = convergenceCondition(lawFrequencyResponse(d, cfg, G, w), Gt);
    c.has_verdict = true;
  }
  return c;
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
  const study::StudyCaseResult nominal = runCase(base, iterations).run;
  r.max_error = nominal.max_error;
  r.rms_error = nominal.rms_error;
  r.convergence = judgeConvergence(r.max_error, r.rms_error);
  r.max_abs_u = nominal.max_abs_u;
  r.clamped_learning =
      (nominal.clamped.size() > 1 ? nominal.clamped.tail(nominal.clamped.size() - 1).sum() : 0) +
      nominal.clamped_adjoint.sum();
  r.trials_used = iterations + 1 + static_cast<int>(nominal.clamped_adjoint.size());
  for (double s : scales) {
    const Case c = runCase(withDesignModelScaled(base, s), iterations);
    const Convergence cv = judgeConvergence(c.run.max_error, c.run.rms_error);
    MismatchPoint m;
    m.scale = s;
    m.final_ratio = cv.final_ratio;
    m.converged = cv.converged;
    if (c.has_verdict) {
      m.has_verdict = true;
      m.frequency_max_factor = c.verdict.max_factor;
      m.frequency_holds = c.verdict.holds();
      m.agrees = m.frequency_holds == m.converged;
    }
    r.mismatch.push_back(m);
  }
  return r;
}

}  // namespace flexarm::compare
