#include "study/estimator_study.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "control/closed_loop.hpp"
#include "control/lqg.hpp"
#include "estimation/arm_angle_estimator.hpp"
#include "ilc/matrix_free_analysis.hpp"
#include "ilc/trial_channel.hpp"
#include "model/rig_simulator.hpp"

namespace flexarm::study {
namespace {

[[noreturn]] void invalid(const std::string& field, double value, const std::string& why) {
  std::ostringstream msg;
  msg << "estimator study: " << field << " = " << value << ": " << why;
  throw std::invalid_argument(msg.str());
}

void validateCase(const StudyCase& c, int iterations) {
  if (c.estimator != "accelerometer" && c.estimator != "kalman" && c.estimator != "model")
    throw std::invalid_argument("estimator study: estimator = '" + c.estimator +
                                "': must be accelerometer, kalman or model");
  if (!std::isfinite(c.ja_over_k_error) || c.ja_over_k_error <= -1.0)
    invalid("ja_over_k_error", c.ja_over_k_error, "must be finite and > -1");
  if (!std::isfinite(c.R2)) invalid("R2", c.R2, "must be finite");
  if (iterations < 0) invalid("iterations", iterations, "must be >= 0");
}

}  // namespace

StudyCaseResult runStudyCase(const ExperimentConfig& cfg, const ExperimentDesign& d,
                             const StudyCase& c, int iterations) {
  validateCase(c, iterations);
  const int N = d.N;
  const int K = iterations;
  ArmEstimatorParams ep = estimatorParams(cfg);
  const double ja_over_k_nominal = ep.Ja / ep.k;
  ep.Ja *= 1.0 + c.ja_over_k_error;
  if (c.estimator == "kalman" && c.R2 > 0.0) ep.R2 = c.R2;
  std::unique_ptr<ArmAngleEstimator> estimator = makeArmAngleEstimator(c.estimator, ep);

  StudyCaseResult res;
  res.c = c;
  res.R2 = ep.R2;
  res.max_error.resize(K + 1);
  res.max_error_estimate.resize(K + 1);
  res.rms_error.resize(K + 1);
  res.estimate_rms_error.resize(K + 1);

  RigSimulator rig(cfg.simulator, cfg.sample_time);
  LqgController lqg(d.lqg);
  const Eigen::VectorXd& ref = d.reference.angle;  // r(0 .. N)
  const double u_max = cfg.controller.u_max;
  const double du_max = cfg.controller.du_max;
  const bool adjoint = d.learning_law->adjointTrials();
  res.clamped = Eigen::VectorXi::Zero(K + 1);
  res.clamped_adjoint = Eigen::VectorXi::Zero(adjoint ? K : 0);
  Eigen::VectorXd U = Eigen::VectorXd::Zero(N);
  Eigen::VectorXd applied(N);
  Eigen::VectorXd theta_a(N + 1), theta_hat(N + 1);
  // One trial with feed-forward `ff` on the rig reset to `trial`; fills applied, theta_a and
  // theta_hat; returns the samples the controller's limits changed.
  const auto runTrial = [&](const Eigen::VectorXd& ff, int trial) {
    rig.reset(trial);
    lqg.reset();
    estimator->reset();
    int clamped = 0;
    double last_u = 0.0;  // u(-1): the rig at rest, as the controller starts
    for (int t = 0; t <= N; ++t) {
      const RigMeasurement m = rig.measure();
      theta_a(t) = rig.state()(0);
      theta_hat(t) = estimator->step({m.theta_m, m.arm_acc, m.theta_a_encoder});
      if (t < N) {
        const LqgController::Step s = lqg.step(m.theta_m, ref(t), ff(t));
        // The controller's limits (services/controller/controller_core.cpp).
        const double wanted = s.u_fb + ff(t);
        const double bounded = std::clamp(wanted, -u_max, u_max);
        const double u = std::clamp(bounded, last_u - du_max, last_u + du_max);
        if (u != wanted) ++clamped;
        last_u = u;
        applied(t) = u;
        res.max_abs_u = std::max(res.max_abs_u, std::abs(u));
        rig.apply(u);
      }
    }
    return clamped;
  };
  for (int k = 0; k <= K; ++k) {
    res.clamped(k) = runTrial(U, k);
    const Eigen::VectorXd e = ref.tail(N) - theta_a.tail(N);
    const Eigen::VectorXd e_hat = ref.tail(N) - theta_hat.tail(N);
    res.max_error(k) = e.cwiseAbs().maxCoeff();
    res.rms_error(k) = std::sqrt(e.squaredNorm() / N);
    res.max_error_estimate(k) = e_hat.cwiseAbs().maxCoeff();
    res.estimate_rms_error(k) = std::sqrt((theta_hat - theta_a).squaredNorm() / (N + 1));
    if (k < K) {
      TrialData trial{U, e_hat, applied, Eigen::VectorXd()};
      if (adjoint) {
        const Eigen::VectorXd U_adj = d.learning_law->adjointInput(trial);
        if (U_adj.size() != N)
          throw std::runtime_error("estimator study: the adjoint trial's input has a wrong size");
        res.clamped_adjoint(k) = runTrial(U_adj, -1 - k);
        trial.adjoint_E = ref.tail(N) - theta_hat.tail(N);
      }
      Eigen::VectorXd next = d.learning_law->next(trial);
      if (next.size() != N) throw std::runtime_error("estimator study: the ILC update failed");
      U = std::move(next);
    }
  }

  if (c.estimator == "accelerometer" && d.updater) {
    const ClosedLoop truth = composeClosedLoop(cfg.simulator.plant, cfg.sample_time, d.lqg);
    const TrialChannel learn = TrialChannel::fromClosedLoop(
        truth, accelerometerEstimateRow(truth, ep.r, ja_over_k_nominal * (1.0 + c.ja_over_k_error)),
        N);
    const TrialChannel eval = TrialChannel::fromClosedLoop(truth, truth.C_arm, N);
    MatrixFreeOptions options;
    options.norm2 = false;
    const IlcPrediction p =
        predictIlcMatrixFree(*d.updater, learn, eval, d.ref_in, d.ref_out, K, options);
    res.has_prediction = true;
    res.predicted_max_error = p.max_error;
    res.predicted_spectral_radius = p.spectral_radius;
  }
  return res;
}

StudyVerdict judgeSweep(const std::vector<StudyCaseResult>& cases, double factor) {
  if (cases.empty()) throw std::invalid_argument("estimator study: judgeSweep: no cases");
  const StudyCaseResult* nominal = nullptr;
  for (const StudyCaseResult& r : cases) {
    if (r.c.estimator != cases.front().c.estimator)
      throw std::invalid_argument("estimator study: judgeSweep: estimators '" +
                                  cases.front().c.estimator + "' and '" + r.c.estimator +
                                  "' mixed in one sweep");
    if (r.c.ja_over_k_error == 0.0) nominal = &r;
  }
  if (!nominal)
    throw std::invalid_argument("estimator study: judgeSweep: the sweep of '" +
                                cases.front().c.estimator + "' has no case with error 0");
  StudyVerdict v;
  v.factor = factor;
  v.converged = true;
  const Eigen::Index K = nominal->max_error.size() - 1;
  v.nominal_final_rms_error = nominal->rms_error(K);
  double worst_rms = 0.0;
  for (const StudyCaseResult& r : cases) {
    const Eigen::Index last = r.max_error.size() - 1;
    worst_rms = std::max(worst_rms, r.estimate_rms_error(0));
    v.final_error_ratio = std::max(v.final_error_ratio, r.max_error(last) / nominal->max_error(K));
    v.converged = v.converged && r.max_error(last) < r.max_error(0);
  }
  v.estimate_rms_ratio = worst_rms / nominal->estimate_rms_error(0);
  v.estimate_rms_increase = worst_rms - nominal->estimate_rms_error(0);
  v.holds = v.converged && v.final_error_ratio <= factor &&
            v.estimate_rms_increase < v.nominal_final_rms_error;
  return v;
}

}  // namespace flexarm::study
