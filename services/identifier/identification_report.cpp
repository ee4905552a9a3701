#include "identifier/identification_report.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

namespace flexarm::identifier {
namespace {

// The shortest of 15, 16, 17 significant digits that reads back as the same double.
std::string g17(double v) {
  char buf[40];
  for (const int digits : {15, 16}) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) return buf;
  }
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

nlohmann::json params(const FlexibleJointParams& p) {
  return {
      {"Ja", num(p.Ja)}, {"k", num(p.k)}, {"b", num(p.b)}, {"f", num(p.f)}, {"ktau", num(p.ktau)}};
}

nlohmann::json vec(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(num(v(i)));
  return a;
}

nlohmann::json test(const CorrelationTest& t) {
  return {{"first_lag", t.first_lag},
          {"max_lag", t.first_lag + static_cast<int>(t.correlation.size()) - 1},
          {"bound", num(t.bound)},
          {"outside", t.outside},
          {"max_abs", num(t.max_abs)},
          {"passed", t.passed},
          {"correlation", vec(t.correlation)}};
}

YAML::Node modelNode(const FlexibleJointParams& p) {
  YAML::Node n(YAML::NodeType::Map);
  const std::pair<const char*, double> fields[] = {
      {"Ja", p.Ja}, {"k", p.k}, {"b", p.b}, {"f", p.f}, {"ktau", p.ktau}, {"Jm", p.Jm}, {"r", p.r}};
  for (const auto& [name, v] : fields) n[name] = YAML::Load(g17(v));
  n.SetStyle(YAML::EmitterStyle::Flow);
  return n;
}

}  // namespace

IdentificationOptions identificationOptions(const ExperimentConfig& cfg) {
  IdentificationOptions o;
  o.pem.focus = parsePemFocus(cfg.identification.focus);
  return o;
}

FlexibleJointParams initialGuess(const ExperimentConfig& cfg) {
  FlexibleJointParams p = cfg.model;
  const double s = cfg.identification.initial_guess_scale;
  p.Ja *= s;
  p.k *= s;
  p.b *= s;
  p.f *= s;
  p.ktau *= s;
  return p;
}

IdentificationResult identify(const ExperimentConfig& cfg, const IdentificationData& record) {
  return identifyFlexibleJoint(record, initialGuess(cfg), identificationOptions(cfg));
}

std::string modelYaml(const FlexibleJointParams& p, const std::string& comment) {
  std::string out;
  std::istringstream lines(comment);
  std::string line;
  while (std::getline(lines, line)) out += "# " + line + "\n";
  out += "model: {Ja: " + g17(p.Ja) + ", k: " + g17(p.k) + ", b: " + g17(p.b) + ", f: " + g17(p.f) +
         ", ktau: " + g17(p.ktau) + ", Jm: " + g17(p.Jm) + ", r: " + g17(p.r) + "}\n";
  return out;
}

nlohmann::json toJson(const IdentificationResult& r, const FlexibleJointParams& initial,
                      double elapsed_s) {
  const GreyBoxEstimate& e = r.estimate;
  const FlexibleJointParams& p = e.model.params;
  nlohmann::json j = params(p);
  j["std"] = {{"Ja", num(e.std.Ja)},
              {"k", num(e.std.k)},
              {"b", num(e.std.b)},
              {"f", num(e.std.f)},
              {"ktau", num(e.std.ktau)}};
  j["fit_percent"] = num(r.validation.fit_percent);
  j["Jm"] = p.Jm;
  j["r"] = p.r;
  j["input_offset"] = num(e.model.input_offset);
  j["input_offset_std"] = num(e.input_offset_std);
  j["focus"] = pemFocusName(e.focus);
  j["initial"] = params(initial);
  j["sample_time"] = num(r.sample_time);
  j["samples"] = {{"estimation", r.estimation_samples}, {"validation", r.validation_samples}};
  j["means_removed"] = {{"u", num(r.u_mean)}, {"theta_m", num(r.y_mean)}};
  j["noise"] = {{"innovations_std", num(std::sqrt(e.noise_variance))},
                {"measurement_std", num(e.measurement_noise_std)},
                {"input_std", num(e.input_noise_std)},
                {"arm_std", num(e.arm_noise_std)}};
  j["whiteness"] = test(r.whiteness);
  j["cross_correlation"] = test(r.cross_correlation);
  j["minimiser"] = {{"iterations", e.iterations},
                    {"function_evaluations", e.function_evaluations},
                    {"jacobian_evaluations", e.jacobian_evaluations},
                    {"converged", e.converged},
                    {"status", e.status},
                    {"initial_cost", num(e.initial_cost)},
                    {"cost", num(e.cost)}};
  j["elapsed_s"] = num(elapsed_s);
  // Fig. 3: the measured validation half is theta_m of the record from sample first_sample
  // on, means_removed.theta_m subtracted; `simulated` is the model's simulation of it, from
  // the estimated initial state x0.
  j["validation"] = {{"first_sample", r.estimation_samples},
                     {"fit_percent", num(r.validation.fit_percent)},
                     {"x0", vec(r.validation.x0)},
                     {"simulated", vec(r.validation.simulated)}};
  j["bode"] = {
      {"omega", vec(r.bode.omega)},
      {"motor",
       {{"magnitude", vec(r.bode.magnitude_motor)}, {"phase_deg", vec(r.bode.phase_motor)}}},
      {"arm", {{"magnitude", vec(r.bode.magnitude_arm)}, {"phase_deg", vec(r.bode.phase_arm)}}}};
  return j;
}

std::string formatReport(const IdentificationResult& r, const FlexibleJointParams& initial,
                         const FlexibleJointParams* truth, double elapsed_s) {
  const GreyBoxEstimate& e = r.estimate;
  const FlexibleJointParams& p = e.model.params;
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line,
                "identification: %lld + %lld samples (estimation + validation), focus %s, "
                "%d iterations, %.2f s%s\n",
                static_cast<long long>(r.estimation_samples),
                static_cast<long long>(r.validation_samples), pemFocusName(e.focus), e.iterations,
                elapsed_s, e.converged ? "" : " (NOT converged)");
  out += line;
  if (truth) {
    std::snprintf(line, sizeof line, "  %-6s %12s %12s %12s %12s %9s\n", "", "start", "estimate",
                  "std", "true", "error");
  } else {
    std::snprintf(line, sizeof line, "  %-6s %12s %12s %12s\n", "", "start", "estimate", "std");
  }
  out += line;
  const struct {
    const char* name;
    double start, value, sd, truth;
  } rows[] = {{"Ja", initial.Ja, p.Ja, e.std.Ja, truth ? truth->Ja : 0.0},
              {"k", initial.k, p.k, e.std.k, truth ? truth->k : 0.0},
              {"b", initial.b, p.b, e.std.b, truth ? truth->b : 0.0},
              {"f", initial.f, p.f, e.std.f, truth ? truth->f : 0.0},
              {"ktau", initial.ktau, p.ktau, e.std.ktau, truth ? truth->ktau : 0.0}};
  for (const auto& row : rows) {
    if (truth) {
      std::snprintf(line, sizeof line, "  %-6s %12.6g %12.6g %12.2g %12.6g %+8.2f%%\n", row.name,
                    row.start, row.value, row.sd, row.truth, 100.0 * (row.value / row.truth - 1.0));
    } else {
      std::snprintf(line, sizeof line, "  %-6s %12.6g %12.6g %12.2g\n", row.name, row.start,
                    row.value, row.sd);
    }
    out += line;
  }
  std::snprintf(line, sizeof line, "  input offset %.4g V (+- %.2g); innovations std %.3g rad",
                e.model.input_offset, e.input_offset_std, std::sqrt(e.noise_variance));
  out += line;
  if (e.focus == PemFocus::kPrediction) {
    std::snprintf(line, sizeof line, " (measurement %.3g rad, input %.3g V, arm torque %.3g N m)",
                  e.measurement_noise_std, e.input_noise_std, e.arm_noise_std);
    out += line;
  }
  out += "\n";
  std::snprintf(line, sizeof line,
                "  validation fit %.2f %% (simulation of theta_m on the validation half, initial "
                "state estimated)\n",
                r.validation.fit_percent);
  out += line;
  auto testLine = [&](const char* what, const CorrelationTest& t, const char* pass,
                      const char* fail) {
    std::snprintf(line, sizeof line, "  %s: %d of %d lags outside +-%.3f (max |r| %.3f): %s\n",
                  what, t.outside, static_cast<int>(t.correlation.size()), t.bound, t.max_abs,
                  t.passed ? pass : fail);
    out += line;
  };
  testLine("residual whiteness (lags 1..25)", r.whiteness, "white", "not white");
  testLine("input-residual correlation (lags 0..25)", r.cross_correlation, "uncorrelated",
           "correlated");
  return out;
}

std::string identifiedConfigYaml(const std::string& yaml, const FlexibleJointParams& estimate,
                                 const FlexibleJointParams& true_plant) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(std::string("identifiedConfigYaml: not valid YAML: ") + e.what());
  }
  if (!root.IsMap()) throw std::runtime_error("identifiedConfigYaml: the config is not a mapping");
  root["model"] = modelNode(estimate);
  if (!root["simulator"] || root["simulator"].IsNull())
    root["simulator"] = YAML::Node(YAML::NodeType::Map);
  if (!root["simulator"].IsMap())
    throw std::runtime_error("identifiedConfigYaml: simulator is not a mapping");
  root["simulator"]["model"] = modelNode(true_plant);
  // The true plant is this rig's, drawn already: drawing it again would give another rig.
  if (root["simulator"]["spread"]) root["simulator"]["spread"] = 0.0;
  YAML::Emitter out;
  out << root;
  return std::string(
             "# The experiment config with model: the identified estimate and\n"
             "# simulator.model: the true plant of the simulated rig.\n") +
         out.c_str() + "\n";
}

}  // namespace flexarm::identifier
