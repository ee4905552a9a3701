// flexarm-study-estimator: the estimator study of report §4 (ref. [5]) on the simulated rig.
//   flexarm-study-estimator [--config FILE] [--iterations K] [--errors LIST] [--r2 LIST]
//                           [--r2-errors LIST] [--factor F] [--out FILE] [--json]
// Sweeps the error in Ja_hat/k_hat for the eq. (10), Kalman and model estimators and R2 of the
// Kalman estimator over decades; prints a table (or, with --json, the JSON) and states whether
// the report's claim holds. Exit status: 0, 2 for a bad config or option, 1 on a failure.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "cli/load_config.hpp"
#include "config/experiment_config.hpp"
#include "config/experiment_design.hpp"
#include "study/estimator_study.hpp"

namespace {

using flexarm::study::StudyCase;
using flexarm::study::StudyCaseResult;
using flexarm::study::StudyVerdict;
using nlohmann::json;

json vec(const Eigen::VectorXd& v) {
  return json(std::vector<double>(v.data(), v.data() + v.size()));
}

json caseJson(const StudyCaseResult& r) {
  json j;
  j["estimator"] = r.c.estimator;
  j["ja_over_k_error"] = r.c.ja_over_k_error;
  j["R2"] = r.R2;
  j["max_error"] = vec(r.max_error);
  j["max_error_estimate"] = vec(r.max_error_estimate);
  j["rms_error"] = vec(r.rms_error);
  j["estimate_rms_error"] = vec(r.estimate_rms_error);
  j["final_max_error"] = r.max_error(r.max_error.size() - 1);
  if (r.has_prediction) {
    j["predicted_max_error"] = vec(r.predicted_max_error);
    j["predicted_spectral_radius"] = r.predicted_spectral_radius;
  }
  return j;
}

json verdictJson(const StudyVerdict& v) {
  return {{"factor", v.factor},
          {"final_error_ratio", v.final_error_ratio},
          {"estimate_rms_ratio", v.estimate_rms_ratio},
          {"estimate_rms_increase", v.estimate_rms_increase},
          {"nominal_final_rms_error", v.nominal_final_rms_error},
          {"converged", v.converged},
          {"holds", v.holds}};
}

std::string verdictText(const std::string& what, const StudyVerdict& v, double lo, double hi) {
  char buf[768];
  std::snprintf(buf, sizeof buf,
                "%s: over Ja/k errors %+.0f %% .. %+.0f %% the final ILC max error is at most "
                "%.2f x the nominal case's (bound %.2f x)%s; the mismatch adds at most %.2g rad "
                "to the estimate's rms error (%.2f x the nominal), %s the %.2g rad rms error "
                "the nominal ILC leaves: the claim %s.",
                what.c_str(), 100.0 * lo, 100.0 * hi, v.final_error_ratio, v.factor,
                v.converged ? "" : ", and some case does not converge", v.estimate_rms_increase,
                v.estimate_rms_ratio,
                v.estimate_rms_increase < v.nominal_final_rms_error ? "below" : "not below",
                v.nominal_final_rms_error, v.holds ? "holds" : "does not hold");
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"flexarm-study-estimator: sensitivity of the arm-angle estimate to Ja/k and R2"};
  std::string config_path = FLEXARM_DEFAULT_CONFIG;
  std::string out_path;
  int iterations = -1;
  bool as_json = false;
  double factor = 1.5;
  std::vector<double> errors = {-0.5, -0.4, -0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3, 0.4, 0.5};
  std::vector<double> r2 = {1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1e0, 1e1, 1e2, 1e3, 1e4};
  std::vector<double> r2_errors = {-0.5, 0.0, 0.5};
  app.add_option("--config", config_path, "experiment YAML")->capture_default_str();
  app.add_option("--iterations", iterations, "learning trials per case (default ilc.iterations)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--errors", errors, "relative errors of Ja_hat/k_hat (must include 0)")
      ->delimiter(',');
  app.add_option("--r2", r2, "R2 values of the Kalman estimator")
      ->delimiter(',')
      ->check(CLI::PositiveNumber);
  app.add_option("--r2-errors", r2_errors, "Ja/k errors at which R2 is swept")->delimiter(',');
  app.add_option("--factor", factor, "the claim holds when worst/nominal <= factor")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--out", out_path, "also write the JSON to this file");
  app.add_flag("--json", as_json, "JSON on stdout instead of the table");
  CLI11_PARSE(app, argc, argv);

  bool has_zero = false;
  for (double e : errors) has_zero = has_zero || e == 0.0;
  if (!has_zero) {
    std::fprintf(stderr, "flexarm-study-estimator: --errors must include 0 (the nominal case)\n");
    return 2;
  }
  flexarm::ExperimentConfig cfg;
  if (!flexarm::cli::loadConfigOrReport(config_path, cfg)) return 2;
  try {
    const flexarm::ExperimentDesign d = flexarm::designExperiment(cfg);
    const int K = iterations >= 0 ? iterations : cfg.ilc.iterations;
    const double lo = *std::min_element(errors.begin(), errors.end());
    const double hi = *std::max_element(errors.begin(), errors.end());

    json j;
    j["config"] = config_path;
    j["iterations"] = K;
    j["samples"] = d.N;
    j["measure"] = "true arm angle (simulator state), not the quantised arm encoder";
    j["ja_over_k_errors"] = errors;
    j["r2_values"] = r2;
    j["configured_R2"] = flexarm::estimatorParams(cfg).R2;
    std::map<std::string, StudyVerdict> verdicts;
    for (const std::string est : {"accelerometer", "kalman", "model"}) {
      std::vector<StudyCaseResult> sweep;
      json cases = json::array();
      for (double e : errors) {
        sweep.push_back(flexarm::study::runStudyCase(cfg, d, StudyCase{est, e, 0.0}, K));
        cases.push_back(caseJson(sweep.back()));
      }
      verdicts[est] = flexarm::study::judgeSweep(sweep, factor);
      j["ja_k_sweep"][est] = cases;
      j["verdicts"][est] = verdictJson(verdicts[est]);
    }
    j["r2_sweep"] = json::array();
    for (double e : r2_errors) {
      json cases = json::array();
      for (double v : r2)
        cases.push_back(
            caseJson(flexarm::study::runStudyCase(cfg, d, StudyCase{"kalman", e, v}, K)));
      j["r2_sweep"].push_back({{"ja_over_k_error", e}, {"cases", cases}});
    }
    const StudyVerdict& acc = verdicts["accelerometer"];
    const StudyVerdict& kal = verdicts["kalman"];
    j["claim_holds"] = acc.holds;
    j["verdict"] = verdictText("eq. (10) estimate", acc, lo, hi);
    j["verdict_kalman"] = verdictText("Kalman estimate (configured R2)", kal, lo, hi);
    j["verdict_model"] =
        verdictText("model-only estimate (R2 -> infinity)", verdicts["model"], lo, hi);
    if (!out_path.empty()) {
      std::ofstream f(out_path);
      f << j.dump(2) << "\n";
      if (!f) {
        std::fprintf(stderr, "flexarm-study-estimator: cannot write --out %s\n", out_path.c_str());
        return 1;
      }
    }
    if (as_json) {
      std::cout << j.dump(2) << "\n";
      return 0;
    }
    std::printf("estimator study  config %s, %d iterations per case, true arm angle\n\n",
                config_path.c_str(), K);
    std::printf("%-14s %8s  %14s  %14s  %14s\n", "estimator", "Ja/k err", "rms(est) k=0",
                "max|e_0|", "max|e_K|");
    for (const std::string est : {"accelerometer", "kalman", "model"})
      for (const json& c : j["ja_k_sweep"][est]) {
        const auto& me = c["max_error"];
        std::printf("%-14s %+7.0f%%  %14.4e  %14.4e  %14.4e\n", est.c_str(),
                    100.0 * c["ja_over_k_error"].get<double>(),
                    c["estimate_rms_error"][0].get<double>(), me.front().get<double>(),
                    me.back().get<double>());
      }
    std::printf("\nKalman, R2 sweep:\n%8s  %10s  %14s  %14s\n", "Ja/k err", "R2", "rms(est) k=0",
                "max|e_K|");
    for (const json& s : j["r2_sweep"])
      for (const json& c : s["cases"])
        std::printf("%+7.0f%%  %10.1e  %14.4e  %14.4e\n",
                    100.0 * s["ja_over_k_error"].get<double>(), c["R2"].get<double>(),
                    c["estimate_rms_error"][0].get<double>(), c["final_max_error"].get<double>());
    std::printf("\n%s\n%s\n%s\n", j["verdict"].get<std::string>().c_str(),
                j["verdict_kalman"].get<std::string>().c_str(),
                j["verdict_model"].get<std::string>().c_str());
    return 0;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "flexarm-study-estimator: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "flexarm-study-estimator: %s\n", e.what());
    return 1;
  }
}
