// flexarm-design: the controller and ILC design of an experiment, purely by computation.
//   flexarm-design [--config FILE] [--json] [--analysis A] [--margin M] [--identification F]
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/load_config.hpp"
#include "config/experiment_config.hpp"
#include "config/experiment_design.hpp"
#include "control/closed_loop.hpp"
#include "identification/frequency_response_estimate.hpp"
#include "identification/io_data.hpp"
#include "identification/model_validation.hpp"
#include "ilc/frequency_condition.hpp"
#include "ilc/gradient_ilc.hpp"
#include "ilc/heuristic_design.hpp"

namespace {

using nlohmann::json;

json toJson(const Eigen::MatrixXd& m) {
  json rows = json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    json row = json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    rows.push_back(row);
  }
  return rows;
}

json vec(const Eigen::VectorXd& v) {
  return json(std::vector<double>(v.data(), v.data() + v.size()));
}

json poles(const Eigen::VectorXcd& p) {
  json out = json::array();
  for (Eigen::Index i = 0; i < p.size(); ++i) out.push_back({p(i).real(), p(i).imag()});
  return out;
}

json params(const flexarm::FlexibleJointParams& p) {
  return {{"Ja", p.Ja},     {"k", p.k},   {"b", p.b}, {"f", p.f},
          {"ktau", p.ktau}, {"Jm", p.Jm}, {"r", p.r}};
}

json bode(const flexarm::BodeData& b) {
  return {{"magnitude_motor", vec(b.magnitude_motor)},
          {"phase_motor", vec(b.phase_motor)},
          {"magnitude_arm", vec(b.magnitude_arm)},
          {"phase_arm", vec(b.phase_arm)}};
}

// Keys for the results report (tools/report): the sampled reference, the model and the true
// plant with their Bode data, the ILC and estimator settings.
void addReportKeys(json& j, const flexarm::ExperimentConfig& cfg,
                   const flexarm::ExperimentDesign& d) {
  const double T = cfg.sample_time;
  j["reference"] = vec(d.reference.angle);
  j["model"] = params(cfg.model);
  j["true_plant"] = params(cfg.simulator.plant);
  const Eigen::VectorXd w = flexarm::logFrequencyGrid(0.5, 3.14159265358979323846 / T, 300);
  j["bode"] = {{"omega", vec(w)},
               {"model", bode(flexarm::bodeData(cfg.model, T, w))},
               {"true_plant", bode(flexarm::bodeData(cfg.simulator.plant, T, w))}};
  j["ilc"] = {{"lambda", cfg.ilc.lambda},
              {"rho", cfg.ilc.rho},
              {"iterations", cfg.ilc.iterations},
              {"solver", flexarm::ilcSolverName(cfg.ilc.solver)},
              {"we_windows", cfg.ilc.we.size()},
              {"wu_windows", cfg.ilc.wu.size()},
              {"law", flexarm::ilcLawName(cfg.ilc.law)}};
  if (cfg.ilc.law == flexarm::IlcLaw::kHeuristic)
    j["ilc"]["heuristic"] = {{"gain", cfg.ilc.heuristic.gain},
                             {"lead", cfg.ilc.heuristic.lead},
                             {"order", cfg.ilc.heuristic.filter_order},
                             {"cutoff_hz", cfg.ilc.heuristic.cutoff_hz}};
  if (const auto* g = dynamic_cast<const flexarm::GradientIlc*>(d.updater.get()))
    j["ilc"]["gradient"] = {
        {"step", g->step()},
        {"automatic", cfg.ilc.gradient.step == 0.0},
        {"monotone_bound", g->monotoneBound()},
        {"hessian_lambda_max", g->hessianNorm()},
        {"rho", cfg.ilc.gradient.rho >= 0.0 ? cfg.ilc.gradient.rho : cfg.ilc.rho}};
  const flexarm::ArmEstimatorParams ep = flexarm::estimatorParams(cfg);
  j["estimator"] = {{"kind", cfg.estimator.kind},
                    {"Ja", ep.Ja},
                    {"k", ep.k},
                    {"fa", ep.fa},
                    {"R1", ep.R1},
                    {"R2", ep.R2}};
}

// |Q(1 - L G)| over frequency for the law of the design, with G of the model it was designed
// on and of the simulator's true plant (frequency_condition.hpp), on the Bode grid.
struct FrequencyView {
  Eigen::VectorXd omega;  // [rad/s]
  flexarm::ConvergenceCondition model, true_plant;
  flexarm::HeuristicDesign heuristic;  // the helper's pick for the model (heuristic_design.hpp)
};

// The condition with G from an identification record: theta_m / u estimated by Welch
// (frequency_response_estimate.hpp, the differenced angle), theta_a / u as that times the
// model's theta_a / theta_m, the loop closed by the design's LQG (ilcChannelResponse). Judged
// where the estimate's coherence is at least kCoherent.
constexpr double kCoherent = 0.9;

struct MeasuredView {
  Eigen::VectorXd omega;      // [rad/s], the estimate's bins
  Eigen::VectorXd coherence;  // of u -> theta_m
  Eigen::VectorXd factor;     // |Q(1 - L G)| with the measured G, every bin
  Eigen::Index coherent = 0;  // bins with coherence >= kCoherent
  double max = 0.0;           // the largest factor over those
  double at_omega = 0.0;
  int segments = 0;
};

MeasuredView measuredView(const flexarm::ExperimentConfig& cfg, const flexarm::ExperimentDesign& d,
                          const flexarm::IdentificationData& rec) {
  const double T = cfg.sample_time;
  flexarm::SpectralOptions so;
  so.segment = static_cast<int>(std::min<Eigen::Index>(512, rec.size() - 1));
  so.integrating = true;
  const flexarm::FrequencyResponseEstimate e = flexarm::estimateFrequencyResponse(rec.u, rec.y, so);
  const flexarm::PlantResponse model = flexarm::plantFrequencyResponse(cfg.model, T, e.w);
  const Eigen::VectorXcd P_arm = e.response.cwiseProduct(model.arm.cwiseQuotient(model.motor));
  const Eigen::VectorXcd G = flexarm::ilcChannelResponse(d.lqg, e.response, P_arm, e.w);
  const flexarm::ClosedLoop& cl = d.closed_loop;
  const Eigen::VectorXcd Gm = flexarm::liftedFrequencyResponse(cl.A, cl.B_ilc, cl.C_arm, e.w);
  const flexarm::ConvergenceCondition c =
      flexarm::convergenceCondition(flexarm::lawFrequencyResponse(d, cfg, Gm, e.w), G);
  MeasuredView v;
  v.omega = e.w / T;
  v.coherence = e.coherence;
  v.factor = c.factor;
  v.segments = e.segments;
  for (Eigen::Index i = 0; i < e.w.size(); ++i) {
    if (e.coherence(i) < kCoherent) continue;
    ++v.coherent;
    if (c.factor(i) > v.max) {
      v.max = c.factor(i);
      v.at_omega = v.omega(i);
    }
  }
  return v;
}

FrequencyView frequencyView(const flexarm::ExperimentConfig& cfg,
                            const flexarm::ExperimentDesign& d, double margin) {
  const double T = cfg.sample_time;
  FrequencyView v;
  v.omega = flexarm::logFrequencyGrid(0.05, 3.14159265358979323846 / T, 400);
  const Eigen::VectorXd w = v.omega * T;
  const flexarm::ClosedLoop& cl = d.closed_loop;
  const Eigen::VectorXcd G = flexarm::liftedFrequencyResponse(cl.A, cl.B_ilc, cl.C_arm, w);
  const flexarm::ClosedLoop truth = flexarm::composeClosedLoop(cfg.simulator.plant, T, d.lqg);
  const Eigen::VectorXcd Gt =
      flexarm::liftedFrequencyResponse(truth.A, truth.B_ilc, truth.C_arm, w);
  const flexarm::LawFrequencyResponse law = flexarm::lawFrequencyResponse(d, cfg, G, w);
  v.model = flexarm::convergenceCondition(law, G);
  v.true_plant = flexarm::convergenceCondition(law, Gt);
  flexarm::HeuristicDesignOptions ho;
  ho.margin = margin;
  ho.filter_order = cfg.ilc.heuristic.filter_order;
  ho.max_lead = std::min(ho.max_lead, d.N - 1);
  const double nyquist = 0.5 / T;
  ho.cutoffs_hz.erase(std::remove_if(ho.cutoffs_hz.begin(), ho.cutoffs_hz.end(),
                                     [nyquist](double f) { return f >= nyquist; }),
                      ho.cutoffs_hz.end());
  if (!ho.cutoffs_hz.empty()) v.heuristic = flexarm::designHeuristic(G, w, T, ho);
  return v;
}

json suggestionJson(const flexarm::HeuristicDesign& h, double margin, double T) {
  const double to_hz = 1.0 / (2.0 * 3.14159265358979323846 * T);
  json j = {{"found", h.found}, {"margin", margin}, {"candidates", h.candidates}};
  if (h.found) {
    j["gain"] = h.settings.gain;
    j["lead"] = h.settings.lead;
    j["order"] = h.settings.filter_order;
    j["cutoff_hz"] = h.settings.cutoff_hz;
    j["max_factor"] = h.max_factor;
    j["at_hz"] = h.max_factor_at_w * to_hz;
    j["bandwidth_hz"] = h.bandwidth_w * to_hz;
  } else {
    j["best_max_factor"] = h.best_max_factor;
  }
  return j;
}

json conditionJson(const flexarm::ConvergenceCondition& c, const Eigen::VectorXd& omega) {
  return {{"factor", vec(c.factor)},
          {"max", c.max_factor},
          {"at_hz", omega(c.at) / (2.0 * 3.14159265358979323846)},
          {"holds", c.holds()}};
}

void printMatrix(const char* name, const Eigen::MatrixXd& m) {
  std::printf("%s =\n", name);
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    std::printf("   ");
    for (Eigen::Index j = 0; j < m.cols(); ++j) std::printf(" % .10e", m(i, j));
    std::printf("\n");
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"flexarm-design: LQG and ILC design of an experiment"};
  std::string config_path = FLEXARM_DEFAULT_CONFIG;
  bool as_json = false;
  std::string analysis = "auto";
  app.add_option("--config", config_path, "experiment YAML")->capture_default_str();
  app.add_flag("--json", as_json, "one JSON object on stdout");
  app.add_option("--analysis", analysis,
                 "lifted (dense N x N eigenvalues and SVD), matrix-free (Krylov estimates, "
                 "O(N) memory) or auto (lifted up to N = 1000 samples)")
      ->check(CLI::IsMember({"auto", "lifted", "matrix-free"}))
      ->capture_default_str();
  double margin = 0.1;
  app.add_option("--margin", margin,
                 "the heuristic-law helper's margin: it picks gain, lead and cut-off with "
                 "max |Q(1 - L G)| <= 1 - margin on the model")
      ->check(CLI::Range(1e-6, 1.0 - 1e-6))
      ->capture_default_str();
  std::string identification_csv;
  app.add_option("--identification", identification_csv,
                 "an identification record (CSV t,u,theta_m, e.g. a run's identification.csv): "
                 "the frequency condition also with G estimated from it");
  CLI11_PARSE(app, argc, argv);

  flexarm::ExperimentConfig cfg;
  if (!flexarm::cli::loadConfigOrReport(config_path, cfg)) return 2;
  flexarm::IdentificationData record;
  if (!identification_csv.empty()) {
    try {
      record = flexarm::readIdentificationCsv(identification_csv);
    } catch (const flexarm::DataError& e) {
      std::fprintf(stderr, "flexarm-design: --identification: %s\n", e.what());
      return 2;
    }
    if (std::abs(record.T / cfg.sample_time - 1.0) > 1e-3) {
      std::fprintf(stderr,
                   "flexarm-design: --identification: %s is sampled at T = %g s, the config at "
                   "sample_time = %g s\n",
                   identification_csv.c_str(), record.T, cfg.sample_time);
      return 2;
    }
  }
  try {
    // The lifted analysis needs N x N matrices: O(N^2) memory, O(N^3) time.
    constexpr int kLiftedAnalysisMaxSamples = 1000;
    const bool lifted = analysis == "lifted" ||
                        (analysis == "auto" && cfg.trialSamples() <= kLiftedAnalysisMaxSamples);
    const flexarm::ExperimentDesign d =
        flexarm::designExperiment(cfg, flexarm::DesignOptions{lifted});
    // A law without an operator has nothing to analyse: what follows is the analysis of the
    // linear law it stands for (said so in both outputs). The constrained law: its criterion
    // without the limits, the norm-optimal law. The model-free law, which uses no model: the
    // gradient law with its step and rho on the model, which it is on a noise-free rig equal
    // to the model (model_free_ilc.hpp).
    const bool linear = d.updater != nullptr;
    const bool model_free = cfg.ilc.law == flexarm::IlcLaw::kModelFree;
    flexarm::ExperimentConfig acfg = cfg;
    if (!linear) acfg.ilc.law = flexarm::IlcLaw::kNormOptimal;
    if (model_free) {
      acfg.ilc.law = flexarm::IlcLaw::kGradient;
      acfg.ilc.gradient.step = cfg.ilc.model_free.step;
      acfg.ilc.gradient.rho = cfg.ilc.model_free.rho;
    }
    const flexarm::ExperimentDesign da =
        linear ? flexarm::ExperimentDesign{}
               : flexarm::designExperiment(acfg, flexarm::DesignOptions{lifted});
    const flexarm::ExperimentDesign& a = linear ? d : da;
    const int K = cfg.ilc.iterations;
    const flexarm::IlcPrediction p = flexarm::predictNominal(a, K, false);
    flexarm::MatrixFreeOptions estimate_only;  // the estimate-driven norm is not reported
    estimate_only.norm2 = false;
    const flexarm::IlcPrediction pe = flexarm::predictNominal(a, K, true, estimate_only);
    const int nh = std::min(20, d.N);
    const Eigen::VectorXd h =
        flexarm::impulseResponse(d.closed_loop.A, d.closed_loop.B_ilc, d.closed_loop.C_arm, nh);
    const Eigen::VectorXd ratio = p.max_error / p.max_error(0);

    if (as_json) {
      json j;
      j["config"] = config_path;
      j["sample_time"] = cfg.sample_time;
      j["samples"] = d.N;
      j["Ad"] = toJson(d.lqg.Ad);
      j["Bd"] = vec(d.lqg.Bd);
      j["lqr_gain"] = vec(d.lqg.K.transpose());
      j["nbar"] = d.lqg.Nbar;
      j["kalman_gain"] = vec(d.lqg.L);
      j["kalman_filter_gain"] = vec(d.lqg.M);
      j["controller_poles"] = poles(d.lqg.controller_poles);
      j["observer_poles"] = poles(d.lqg.observer_poles);
      j["impulse_u_to_arm"] = vec(h);
      j["spectral_radius"] = p.spectral_radius;
      j["iteration_norm2"] = p.norm2;
      j["predicted_max_error"] = vec(p.max_error);
      j["predicted_ratio"] = vec(ratio);
      j["predicted_rms_error"] = vec(p.rms_error);
      j["predicted_max_error_estimate_driven"] = vec(pe.max_error);
      j["spectral_radius_estimate_driven"] = pe.spectral_radius;
      addReportKeys(j, cfg, d);
      j["linear_operator"] = linear;
      j["analysis_law"] = flexarm::ilcLawName(acfg.ilc.law);
      if (const auto* c = dynamic_cast<const flexarm::ConstrainedIlc*>(d.learning_law.get()))
        j["ilc"]["constrained"] = {{"margin", cfg.ilc.constrained.margin},
                                   {"max_iterations", cfg.ilc.constrained.max_iterations},
                                   {"tolerance", cfg.ilc.constrained.tolerance},
                                   {"u_limit", c->inputLimit()},
                                   {"du_limit", c->rateLimit()},
                                   {"ilc_limit", c->feedForwardLimit()},
                                   {"lipschitz", c->lipschitz()}};
      if (model_free)
        j["ilc"]["model_free"] = {{"step", cfg.ilc.model_free.step},
                                  {"probe", cfg.ilc.model_free.probe},
                                  {"rho", cfg.ilc.model_free.rho},
                                  {"uses_model", false},
                                  {"trials_per_iteration", 2}};
      const FrequencyView fv = frequencyView(acfg, a, margin);
      j["heuristic_suggestion"] = suggestionJson(fv.heuristic, margin, cfg.sample_time);
      j["frequency_condition"] = {{"omega", vec(fv.omega)},
                                  {"frequency_hz", vec(fv.omega / (2.0 * 3.14159265358979323846))},
                                  {"model", conditionJson(fv.model, fv.omega)},
                                  {"true_plant", conditionJson(fv.true_plant, fv.omega)},
                                  {"weights_as_rho", !cfg.ilc.we.empty() || !cfg.ilc.wu.empty()}};
      if (record.size() > 0) {
        const MeasuredView mv = measuredView(acfg, a, record);
        j["frequency_condition"]["measured"] = {
            {"record", identification_csv},
            {"omega", vec(mv.omega)},
            {"frequency_hz", vec(mv.omega / (2.0 * 3.14159265358979323846))},
            {"coherence", vec(mv.coherence)},
            {"factor", vec(mv.factor)},
            {"coherence_min", kCoherent},
            {"coherent_bins", mv.coherent},
            {"segments", mv.segments},
            {"max", mv.max},
            {"at_hz", mv.at_omega / (2.0 * 3.14159265358979323846)},
            {"holds", mv.coherent > 0 && mv.max < 1.0}};
      }
      std::cout << j.dump(2) << "\n";
      return 0;
    }
    std::printf("flexarm-design  config %s\n", config_path.c_str());
    std::printf("T = %g s, N = %d samples after t = 0\n\n", cfg.sample_time, d.N);
    printMatrix("Ad", d.lqg.Ad);
    printMatrix("Bd", d.lqg.Bd);
    printMatrix("lqr_gain K", d.lqg.K);
    std::printf("nbar = %.10g   (reference gain nbar * r = %.10g)\n", d.lqg.Nbar,
                d.lqg.Nbar * d.lqg.r);
    printMatrix("kalman_gain L (predictor)", d.lqg.L.transpose());
    std::printf("\nimpulse_u_to_arm h(1..%d):\n", nh);
    for (int i = 0; i < nh; ++i) std::printf("  h(%2d) = % .10e\n", i + 1, h(i));
    if (cfg.ilc.law == flexarm::IlcLaw::kHeuristic) {
      const flexarm::HeuristicIlcSettings& h = cfg.ilc.heuristic;
      std::printf(
          "\nILC: heuristic law, gain = %g, lead = %d samples, Q: Butterworth order %d, "
          "cut-off %g Hz, zero phase\n",
          h.gain, h.lead, h.filter_order, h.cutoff_hz);
    } else if (const auto* g = dynamic_cast<const flexarm::GradientIlc*>(d.updater.get())) {
      std::printf(
          "\nILC: gradient law, step beta = %.6g (%s), monotone for beta < 2 / lambda_max = "
          "%.6g, rho = %g\n",
          g->step(), cfg.ilc.gradient.step == 0.0 ? "automatic: 1 / lambda_max" : "given",
          g->monotoneBound(), cfg.ilc.gradient.rho >= 0.0 ? cfg.ilc.gradient.rho : cfg.ilc.rho);
    } else if (const auto* c = dynamic_cast<const flexarm::ConstrainedIlc*>(d.learning_law.get())) {
      std::printf(
          "\nILC: constrained law, lambda = %g, rho = %g, applied |u| <= %.6g V and |du| <= "
          "%.6g V per sample, feed-forward |u_ilc| <= %.6g V (controller.u_max, du_max, "
          "ilc_max less the margin %g)\n  nonlinear: no "
          "operator; the analysis below is that of its criterion without the limits "
          "(norm_optimal)\n",
          cfg.ilc.lambda, cfg.ilc.rho, c->inputLimit(), c->rateLimit(), c->feedForwardLimit(),
          cfg.ilc.constrained.margin);
    } else if (model_free) {
      std::printf(
          "\nILC: model_free law, step beta = %g, probe %g V, rho = %g\n  uses no model: the "
          "gradient Tu^T We E is measured by an adjoint trial after each learning trial (two "
          "trials per iteration); no operator; the analysis below is that of the gradient law "
          "with this step on the model (the law on a noise-free rig equal to the model)\n",
          cfg.ilc.model_free.step, cfg.ilc.model_free.probe, cfg.ilc.model_free.rho);
    } else {
      std::printf("\nILC: norm_optimal law, lambda = %g, rho = %g\n", cfg.ilc.lambda, cfg.ilc.rho);
    }
    std::printf("spectral_radius rho(Q(I - L Tu)) = %.10f   ||Q(I - L Tu)||_2 = %.10f\n",
                p.spectral_radius, p.norm2);
    if (p.matrix_free)
      std::printf("  (matrix-free analysis: Krylov estimates from below, about 5 digits)\n");
    std::printf("  (eq. 10 estimate driving the ILC: spectral radius %.10f)\n", pe.spectral_radius);
    const FrequencyView fv = frequencyView(acfg, a, margin);
    const auto hz = [&](const flexarm::ConvergenceCondition& c) {
      return fv.omega(c.at) / (2.0 * 3.14159265358979323846);
    };
    std::printf(
        "frequency condition max |Q(1 - L G)| (long trial, theta_a): %.6f at %.3g Hz with the "
        "model's G (%s), %.6f at %.3g Hz with the simulator's true plant (%s)\n",
        fv.model.max_factor, hz(fv.model), fv.model.holds() ? "< 1" : "VIOLATED",
        fv.true_plant.max_factor, hz(fv.true_plant), fv.true_plant.holds() ? "< 1" : "VIOLATED");
    if (!cfg.ilc.we.empty() || !cfg.ilc.wu.empty())
      std::printf(
          "  (the we / wu windows have no frequency response: taken as We = 1, Wu = rho)\n");
    if (record.size() > 0) {
      const MeasuredView mv = measuredView(acfg, a, record);
      std::printf(
          "  with G from the identification record %s (theta_m / u by Welch, %d segments; the "
          "arm from the model): %.6f at %.3g Hz over %ld bins of coherence >= %g (%s)\n",
          identification_csv.c_str(), mv.segments, mv.max,
          mv.at_omega / (2.0 * 3.14159265358979323846), static_cast<long>(mv.coherent), kCoherent,
          mv.coherent > 0 && mv.max < 1.0 ? "< 1" : "VIOLATED or no coherent bin");
    }
    const flexarm::HeuristicDesign& hs = fv.heuristic;
    const double to_hz = 1.0 / (2.0 * 3.14159265358979323846 * cfg.sample_time);
    if (hs.found) {
      std::printf(
          "heuristic law for this model, margin %g: ilc: {law: heuristic, heuristic: {gain: %g, "
          "lead: %d, order: %d, cutoff_hz: %g}}\n  max |Q(1 - L G)| %.4f at %.3g Hz, learns "
          "the error up to %.3g Hz (%d candidates)\n",
          margin, hs.settings.gain, hs.settings.lead, hs.settings.filter_order,
          hs.settings.cutoff_hz, hs.max_factor, hs.max_factor_at_w * to_hz, hs.bandwidth_w * to_hz,
          hs.candidates);
    } else {
      std::printf(
          "heuristic law for this model: none of %d candidates meets the margin %g "
          "(best largest factor %.4f)\n",
          hs.candidates, margin, hs.best_max_factor);
    }
    std::printf("\n");
    std::printf("%4s  %14s  %9s  %20s\n", "k", "max|e_k| [rad]", "ratio", "estimate-driven");
    for (int k = 0; k <= K; ++k)
      std::printf("%4d  %14.6e  %8.3f%%  %20.6e\n", k, p.max_error(k), 100.0 * ratio(k),
                  pe.max_error(k));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "flexarm-design: %s\n", e.what());
    return 1;
  }
}
