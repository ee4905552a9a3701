// flexarm-compare-laws: every learning law on the simulated rig, with the same noise, and a
// sweep of the design model's Ja and k (law_comparison.hpp). One process: the rig simulator
// and the law, as the estimator study; each law also runs through the services
// (tools/lab run, ExperimentE2E.*Law*).
//   flexarm-compare-laws [--config FILE] [--laws LIST] [--iterations K] [--scales LIST]
//                        [--model-free-step BETA] [--model-free-probe V] [--json] [--out FILE]
// The model-free law has no model to pick its step from: it takes ilc.model_free of the config
// (present only with ilc.law: model_free), or --model-free-step / --model-free-probe, which win.
// Without either, the comparison gives it the step a lab would start from on this rig: the
// gradient law's automatic one, 1 / lambda_max of the config's design model (with the
// model-free law's rho), computed once and kept through the mismatch sweep (the law itself
// never sees a model). The JSON says which: "model_free_step", "model_free_step_source".
// Exit status: 0; 2 for a bad config or option (naming it); 1 on a failure.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <utility>

#include "cli/load_config.hpp"
#include "compare_laws/law_comparison.hpp"
#include "config/experiment_config.hpp"
#include "config/experiment_design.hpp"

namespace {

using flexarm::IlcLaw;
using flexarm::compare::LawResult;
using nlohmann::json;

json vec(const Eigen::VectorXd& v) {
  return json(std::vector<double>(v.data(), v.data() + v.size()));
}

json lawJson(const LawResult& r) {
  json j;
  j["law"] = flexarm::ilcLawName(r.law);
  j["converged"] = r.convergence.converged;
  j["iterations_to_converge"] = r.convergence.iterations_to_converge >= 0
                                    ? json(r.convergence.iterations_to_converge)
                                    : json(nullptr);
  j["final_ratio"] = r.convergence.final_ratio;
  j["final_rms"] = r.convergence.final_rms;
  j["max_abs_u"] = r.max_abs_u;
  j["trials_used"] = r.trials_used;
  j["clamped_learning"] = r.clamped_learning;
  j["max_error"] = vec(r.max_error);
  j["rms_error"] = vec(r.rms_error);
  j["mismatch"] = json::array();
  for (const auto& m : r.mismatch) {
    json p = {{"scale", m.scale}, {"final_ratio", m.final_ratio}, {"converged", m.converged}};
    p["frequency_max_factor"] = m.has_verdict ? json(m.frequency_max_factor) : json(nullptr);
    p["frequency_holds"] = m.has_verdict ? json(m.frequency_holds) : json(nullptr);
    p["verdict_agrees"] = m.agrees;
    j["mismatch"].push_back(p);
  }
  return j;
}

// 1 / lambda_max(Tu^T We Tu + rho I) of cfg's design model: the gradient law's automatic step
// with the model-free law's rho and We.
double gradientStepOf(const flexarm::ExperimentConfig& cfg) {
  flexarm::ExperimentConfig g = cfg;
  g.ilc.law = IlcLaw::kGradient;
  g.ilc.gradient.step = 0.0;
  g.ilc.gradient.rho = cfg.ilc.model_free.rho;
  const flexarm::ExperimentDesign d = flexarm::designExperiment(g);
  const auto* law = dynamic_cast<const flexarm::GradientIlc*>(d.updater.get());
  if (law == nullptr) throw std::runtime_error("the gradient law's design has no GradientIlc");
  return law->step();
}

bool parseLaw(const std::string& name, IlcLaw& law) {
  for (IlcLaw l : {IlcLaw::kNormOptimal, IlcLaw::kHeuristic, IlcLaw::kGradient,
                   IlcLaw::kConstrained, IlcLaw::kModelFree}) {
    if (name == flexarm::ilcLawName(l)) {
      law = l;
      return true;
    }
  }
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"flexarm-compare-laws: the learning laws on the simulated rig, with model error"};
  std::string config_path = FLEXARM_DEFAULT_CONFIG;
  std::vector<std::string> law_names = {"norm_optimal", "heuristic", "gradient", "constrained",
                                        "model_free"};
  std::vector<double> scales = {0.5, 0.75, 1.0, 1.25, 1.5};
  std::string out_path;
  int iterations = -1;
  double model_free_step = 0.0;
  double model_free_probe = 0.0;
  bool as_json = false;
  app.add_option("--config", config_path, "experiment YAML (each law's section is read)")
      ->capture_default_str();
  app.add_option("--laws", law_names,
                 "laws to compare: norm_optimal, heuristic, gradient, constrained, "
                 "model_free (default: all)")
      ->delimiter(',');
  app.add_option("--iterations", iterations, "learning trials per case (default ilc.iterations)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--scales", scales, "design-model scales of Ja and k for the mismatch sweep")
      ->delimiter(',');
  app.add_option("--model-free-step", model_free_step,
                 "the model-free law's step beta (default: ilc.model_free.step of the config, "
                 "else 1 / lambda_max of the design model)");
  app.add_option("--model-free-probe", model_free_probe,
                 "the model-free law's probe [V] (default: ilc.model_free.probe, 0.5)");
  app.add_option("--out", out_path, "also write the JSON to this file");
  app.add_flag("--json", as_json, "JSON on stdout instead of the table");
  CLI11_PARSE(app, argc, argv);

  std::vector<IlcLaw> laws;
  for (const std::string& name : law_names) {
    IlcLaw law{};
    if (!parseLaw(name, law)) {
      std::fprintf(stderr,
                   "flexarm-compare-laws: --laws: unknown law '%s' (norm_optimal, heuristic, "
                   "gradient, constrained, model_free)\n",
                   name.c_str());
      return 2;
    }
    laws.push_back(law);
  }
  for (double s : scales) {
    if (!(s > 0.0) || !std::isfinite(s)) {
      std::fprintf(stderr, "flexarm-compare-laws: --scales: must be finite and > 0, got %g\n", s);
      return 2;
    }
  }
  for (const auto& [name, value] :
       {std::pair<const char*, double>{"--model-free-step", model_free_step},
        {"--model-free-probe", model_free_probe}}) {
    if (app.count(name) > 0 && !(value > 0.0 && std::isfinite(value))) {
      std::fprintf(stderr, "flexarm-compare-laws: %s: must be finite and > 0, got %g\n", name,
                   value);
      return 2;
    }
  }
  flexarm::ExperimentConfig cfg;
  if (!flexarm::cli::loadConfigOrReport(config_path, cfg)) return 2;
  if (model_free_step > 0.0) cfg.ilc.model_free.step = model_free_step;
  if (model_free_probe > 0.0) cfg.ilc.model_free.probe = model_free_probe;
  std::string step_source = app.count("--model-free-step") > 0 ? "--model-free-step"
                            : cfg.ilc.model_free.step > 0.0    ? "ilc.model_free.step"
                                                               : "";
  try {
    const int K = iterations >= 0 ? iterations : cfg.ilc.iterations;
    json j;
    j["config"] = config_path;
    j["iterations"] = K;
    j["samples"] = cfg.trialSamples();
    j["measure"] = "true arm angle (simulator state); one process: rig simulator and law";
    j["scales"] = scales;
    j["laws"] = json::array();
    if (std::find(laws.begin(), laws.end(), IlcLaw::kModelFree) != laws.end()) {
      if (step_source.empty()) {
        cfg.ilc.model_free.step = gradientStepOf(cfg);
        step_source = "1 / lambda_max of the design model (the gradient law's automatic step)";
      }
      j["model_free_step"] = cfg.ilc.model_free.step;
      j["model_free_probe"] = cfg.ilc.model_free.probe;
      j["model_free_step_source"] = step_source;
    }
    std::vector<LawResult> results;
    for (IlcLaw law : laws) {
      results.push_back(flexarm::compare::compareLaw(cfg, law, K, scales));
      j["laws"].push_back(lawJson(results.back()));
    }
    if (!out_path.empty()) {
      std::ofstream out(out_path);
      out << j.dump(2) << "\n";
      if (!out) throw std::runtime_error("cannot write " + out_path);
    }
    if (as_json) {
      std::cout << j.dump(2) << "\n";
      return 0;
    }
    std::printf(
        "flexarm-compare-laws  config %s, %d learning trials, same noise for every case\n\n",
        config_path.c_str(), K);
    std::printf("%-13s %9s %11s %12s %12s %10s %7s %8s", "law", "converged", "iterations",
                "final ratio", "final rms", "max|u| [V]", "trials", "clamped");
    for (double s : scales) std::printf("  x%-7g", s);
    std::printf("\n");
    for (const LawResult& r : results) {
      char it[16] = "-";
      if (r.convergence.iterations_to_converge >= 0)
        std::snprintf(it, sizeof it, "%d", r.convergence.iterations_to_converge);
      std::printf("%-13s %9s %11s %11.3f%% %12.3e %10.3f %7d %8d", flexarm::ilcLawName(r.law),
                  r.convergence.converged ? "yes" : "NO", it, 100.0 * r.convergence.final_ratio,
                  r.convergence.final_rms, r.max_abs_u, r.trials_used, r.clamped_learning);
      for (const auto& m : r.mismatch)
        std::printf("  %6.2f%%%c", 100.0 * m.final_ratio,
                    !m.agrees ? '?' : (m.converged ? ' ' : '!'));
      std::printf("\n");
    }
    std::printf(
        "\nx s: final ratio with the design model's Ja and k times s (! = did not "
        "converge, as the frequency condition says; ? = the condition and the run disagree); "
        "the rig is simulator.model. clamped: samples of the learning trials (and the "
        "adjoint trials) the controller's limits changed. trials: on the rig, model_free's "
        "adjoint trials included (2 K + 1).\n");
    if (j.contains("model_free_step"))
      std::printf("model_free: step %g (%s), probe %g V\n", cfg.ilc.model_free.step,
                  step_source.c_str(), cfg.ilc.model_free.probe);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "flexarm-compare-laws: %s\n", e.what());
    return 1;
  }
}
