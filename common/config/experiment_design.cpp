#include "config/experiment_design.hpp"

#include "ilc/gradient_ilc.hpp"
#include "ilc/heuristic_ilc.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "ilc/riccati_ilc.hpp"

namespace flexarm {

TrialChannel ExperimentDesign::armChannel() const {
  return TrialChannel::fromClosedLoop(closed_loop, closed_loop.C_arm, N);
}

TrialChannel ExperimentDesign::estimateChannel() const {
  return TrialChannel::fromClosedLoop(closed_loop, estimate_row, N);
}

Eigen::VectorXd windowWeights(const std::vector<WeightWindow>& windows, int N, double T, int first,
                              double fallback) {
  if (windows.empty()) return Eigen::VectorXd::Constant(N, fallback);
  Eigen::VectorXd w = Eigen::VectorXd::Zero(N);
  const double eps = 1e-9 * T;  // sample times are multiples of T; compare with a margin
  const double end = static_cast<double>(first + N - 1) * T;
  for (int i = 0; i < N; ++i) {
    const double t = static_cast<double>(first + i) * T;
    for (const WeightWindow& win : windows) {
      const bool last = i == N - 1 && win.to >= end - eps;
      if (t >= win.from - eps && (t < win.to - eps || last)) {
        w(i) = win.value;
        break;
      }
    }
  }
  return w;
}

ExperimentDesign designExperiment(const ExperimentConfig& cfg, const DesignOptions& options) {
  ExperimentDesign d;
  d.N = cfg.trialSamples();
  d.lqg = designLqg(cfg.model, cfg.sample_time, cfg.lqg);
  d.reference = sampleSCurve(cfg.reference, cfg.sample_time);
  d.ref_in = d.reference.angle.head(d.N);
  d.ref_out = d.reference.angle.tail(d.N);
  d.closed_loop = composeClosedLoop(cfg.model, cfg.sample_time, d.lqg);
  const ArmEstimatorParams ep = estimatorParams(cfg);
  d.estimate_row = accelerometerEstimateRow(d.closed_loop, ep.r, ep.Ja / ep.k);

  d.weights.lambda = cfg.ilc.lambda;
  d.weights.rho = cfg.ilc.rho;
  // e(t) at t T, t = 1 .. N; u(t) at t T, t = 0 .. N-1.
  if (!cfg.ilc.we.empty()) d.weights.we = windowWeights(cfg.ilc.we, d.N, cfg.sample_time, 1, 1.0);
  if (!cfg.ilc.wu.empty())
    d.weights.wu = windowWeights(cfg.ilc.wu, d.N, cfg.sample_time, 0, cfg.ilc.rho);

  d.law = cfg.ilc.law;
  const bool lifted_solver =
      cfg.ilc.law == IlcLaw::kNormOptimal && cfg.ilc.solver == IlcSolver::kLifted;
  d.lifted = options.lifted || lifted_solver;
  if (d.lifted && d.N > kMaxLiftedSamples) {
    std::ostringstream msg;
    msg << "designExperiment: the lifted matrices of N = " << d.N << " samples would take "
        << 8.0 * d.N * static_cast<double>(d.N) / 1e9 << " GB each; the lifted solver and "
        << "analysis are limited to N <= " << kMaxLiftedSamples << " (use the riccati solver)";
    throw std::invalid_argument(msg.str());
  }
  if (d.lifted) {
    d.arm = liftClosedLoop(d.closed_loop, d.closed_loop.C_arm, d.N);
    d.arm_estimate = liftClosedLoop(d.closed_loop, d.estimate_row, d.N);
    d.ilc = std::make_shared<const LiftedIlc>(d.arm.Tu, d.weights);
  }
  d.applied_input = appliedInputModel(d.closed_loop, d.lqg, d.ref_in);
  if (cfg.ilc.law == IlcLaw::kHeuristic) {
    d.updater = std::make_shared<const HeuristicIlc>(d.N, cfg.sample_time, cfg.ilc.heuristic);
  } else if (cfg.ilc.law == IlcLaw::kGradient) {
    d.updater = std::make_shared<const GradientIlc>(d.armChannel(), d.weights, cfg.ilc.gradient);
  } else if (cfg.ilc.law == IlcLaw::kConstrained) {
    auto criterion = std::make_shared<const RiccatiIlc>(d.closed_loop.A, d.closed_loop.B_ilc,
                                                        d.closed_loop.C_arm, d.N, d.weights);
    d.learning_law = std::make_shared<const ConstrainedIlc>(
        std::move(criterion), d.applied_input,
        ActuatorLimits{cfg.controller.u_max, cfg.controller.du_max, cfg.controller.ilcLimit()},
        cfg.ilc.constrained);
    return d;
  } else if (cfg.ilc.law == IlcLaw::kModelFree) {
    d.learning_law = std::make_shared<const ModelFreeIlc>(d.N, cfg.ilc.model_free, d.weights.we);
    return d;
  } else if (lifted_solver) {
    d.updater = d.ilc;
  } else {
    d.updater = std::make_shared<const RiccatiIlc>(d.closed_loop.A, d.closed_loop.B_ilc,
                                                   d.closed_loop.C_arm, d.N, d.weights);
  }
  d.learning_law = std::make_shared<const LinearLaw>(d.updater);
  return d;
}

LawFrequencyResponse lawFrequencyResponse(const ExperimentDesign& d, const ExperimentConfig& cfg,
                                          const Eigen::Ref<const Eigen::VectorXcd>& G_model,
                                          const Eigen::Ref<const Eigen::VectorXd>& w) {
  switch (d.law) {
    case IlcLaw::kHeuristic:
      return heuristicFrequencyResponse(cfg.ilc.heuristic, cfg.sample_time, w);
    case IlcLaw::kGradient: {
      const auto* g = dynamic_cast<const GradientIlc*>(d.updater.get());
      if (g == nullptr)
        throw std::invalid_argument(
            "lawFrequencyResponse: the gradient law's updater is not a GradientIlc");
      const double rho = cfg.ilc.gradient.rho >= 0.0 ? cfg.ilc.gradient.rho : cfg.ilc.rho;
      return gradientFrequencyResponse(G_model, g->step(), rho);
    }
    case IlcLaw::kConstrained:
      throw std::invalid_argument(
          "lawFrequencyResponse: the constrained law is not linear: it has no frequency response");
    case IlcLaw::kModelFree:
      throw std::invalid_argument(
          "lawFrequencyResponse: the model_free law has no model: it has no frequency response");
    case IlcLaw::kNormOptimal:
      break;
  }
  return normOptimalFrequencyResponse(G_model, cfg.ilc.lambda, cfg.ilc.rho);
}

AppliedInputModel appliedInputModel(const ClosedLoop& cl, const LqgDesign& lqg,
                                    const Eigen::Ref<const Eigen::VectorXd>& ref_in) {
  const Eigen::Index n = cl.A.rows();
  if (lqg.K.size() != n / 2 || n != 8) {
    std::ostringstream msg;
    msg << "appliedInputModel: the closed loop has " << n << " states and the LQG gain "
        << lqg.K.size() << " entries; expected 8 and 4";
    throw std::invalid_argument(msg.str());
  }
  AppliedInputModel m;
  m.A = cl.A;
  m.B = cl.B_ilc;
  m.C = Eigen::RowVectorXd::Zero(n);
  m.C.tail(4) = -lqg.K;  // u_fb = -K xhat + Nbar r ref, xhat the last four states
  const double nr = lqg.Nbar * lqg.r;
  m.offset.resize(ref_in.size());
  Eigen::VectorXd z = Eigen::VectorXd::Zero(n);
  for (Eigen::Index t = 0; t < ref_in.size(); ++t) {
    m.offset(t) = m.C.dot(z) + nr * ref_in(t);
    z = cl.A * z + cl.B_ref * ref_in(t);
  }
  return m;
}

IlcPrediction predictNominal(const ExperimentDesign& d, int iterations, bool learn_on_estimate,
                             const MatrixFreeOptions& options) {
  if (!d.updater)
    throw std::invalid_argument(std::string("predictNominal: the ") + ilcLawName(d.law) +
                                " law is not linear: it has no operator to analyse");
  if (d.lifted && d.law == IlcLaw::kNormOptimal) {
    const LiftedChannel& learn = learn_on_estimate ? d.arm_estimate : d.arm;
    IlcPlantChannels ch{learn.Tu, learn.Tr, d.arm.Tu, d.arm.Tr};
    return predictIlc(*d.ilc, ch, d.ref_in, d.ref_out, iterations);
  }
  const TrialChannel arm = d.armChannel();
  const TrialChannel learn = learn_on_estimate ? d.estimateChannel() : arm;
  return predictIlcMatrixFree(*d.updater, learn, arm, d.ref_in, d.ref_out, iterations, options);
}

}  // namespace flexarm
