// flexarm-design: the controller and ILC design of an experiment, purely by computation.
//   flexarm-design [--config FILE] [--json]
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "config/experiment_config.hpp"
#include "ilc/experiment_design.hpp"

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

json vec(const Eigen::VectorXd& v) { return json(std::vector<double>(v.data(), v.data() + v.size())); }

json poles(const Eigen::VectorXcd& p) {
  json out = json::array();
  for (Eigen::Index i = 0; i < p.size(); ++i) out.push_back({p(i).real(), p(i).imag()});
  return out;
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
  app.add_option("--config", config_path, "experiment YAML")->capture_default_str();
  app.add_flag("--json", as_json, "one JSON object on stdout");
  CLI11_PARSE(app, argc, argv);

  flexarm::ExperimentConfig cfg;
  try {
    cfg = flexarm::loadExperimentConfig(config_path);
  } catch (const flexarm::ConfigError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  try {
    const flexarm::ExperimentDesign d = flexarm::designExperiment(cfg);
    const int K = cfg.ilc.iterations;
    const flexarm::IlcPrediction p = flexarm::predictNominal(d, K, false);
    const flexarm::IlcPrediction pe = flexarm::predictNominal(d, K, true);
    const int nh = std::min(20, d.N);
    const Eigen::VectorXd h = d.arm.Tu.col(0).head(nh);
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
      std::cout << j.dump(2) << "\n";
      return 0;
    }
    std::printf("flexarm-design  config %s\n", config_path.c_str());
    std::printf("T = %g s, N = %d samples after t = 0\n\n", cfg.sample_time, d.N);
    printMatrix("Ad", d.lqg.Ad);
    printMatrix("Bd", d.lqg.Bd);
    printMatrix("lqr_gain K", d.lqg.K);
    std::printf("nbar = %.10g   (reference gain nbar * r = %.10g)\n", d.lqg.Nbar, d.lqg.Nbar * d.lqg.r);
    printMatrix("kalman_gain L (predictor)", d.lqg.L.transpose());
    std::printf("\nimpulse_u_to_arm h(1..%d):\n", nh);
    for (int i = 0; i < nh; ++i) std::printf("  h(%2d) = % .10e\n", i + 1, h(i));
    std::printf("\nILC: lambda = %g, rho = %g\n", cfg.ilc.lambda, cfg.ilc.rho);
    std::printf("spectral_radius rho(Q(I - L Tu)) = %.10f   ||Q(I - L Tu)||_2 = %.10f\n",
                p.spectral_radius, p.norm2);
    std::printf("  (eq. 10 estimate driving the ILC: spectral radius %.10f)\n\n", pe.spectral_radius);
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
