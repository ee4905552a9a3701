#pragma once
// What an identification gives its users, shared by flexarm-identifier, flexarm-identify and
// flexarm-run: the estimate from a config (options, initial guess), the model as a config's
// `model:` section, the results as JSON and as text, and the config that designs on the
// estimate while the simulator keeps the true plant.
//
// JSON (one object): Ja, k, b, f, ktau (numbers), std {Ja, k, b, f, ktau}, fit_percent, and
// Jm, r (fixed), input_offset, input_offset_std, focus, initial {Ja, k, b, f, ktau},
// sample_time, samples {estimation, validation}, noise {innovations_std, measurement_std,
// input_std, arm_std}, whiteness and cross_correlation {first_lag, max_lag, bound, outside,
// max_abs, passed, correlation[]}, minimiser {iterations, function_evaluations,
// jacobian_evaluations, converged, status, initial_cost, cost}, elapsed_s, validation
// {first_sample, simulated[]} (the validation half's simulated theta_m, means removed), bode
// {omega[], motor {magnitude[], phase_deg[]}, arm {magnitude[], phase_deg[]}}.
#include <nlohmann/json.hpp>
#include <string>

#include "config/experiment_config.hpp"
#include "identification/identify_flexible_joint.hpp"

namespace flexarm::identifier {

// identification.focus of the config as options (the rest at their defaults).
IdentificationOptions identificationOptions(const ExperimentConfig& cfg);

// The start of the estimate: cfg.model with Ja, k, b, f, ktau times
// cfg.identification.initial_guess_scale (Jm, r as given).
FlexibleJointParams initialGuess(const ExperimentConfig& cfg);

// identifyFlexibleJoint(record, initialGuess(cfg), identificationOptions(cfg)).
IdentificationResult identify(const ExperimentConfig& cfg, const IdentificationData& record);

// "model: {Ja: ..., k: ..., b: ..., f: ..., ktau: ..., Jm: ..., r: ...}\n" after `comment`
// lines (each prefixed with "# "), 17 significant digits: a drop-in for a config.
std::string modelYaml(const FlexibleJointParams& p, const std::string& comment);

nlohmann::json toJson(const IdentificationResult& r, const FlexibleJointParams& initial,
                      double elapsed_s);

// The estimates with their standard deviations (and, when `truth` is given, the true values
// and the relative errors), the fit, the residual tests and the noise, as a few lines of text.
std::string formatReport(const IdentificationResult& r, const FlexibleJointParams& initial,
                         const FlexibleJointParams* truth, double elapsed_s);

// The config `yaml` with its `model:` replaced by `estimate` and `simulator.model` set to
// `true_plant` explicitly (all seven keys), so that the services design on the estimate while
// a simulated plant stays what it was (true_plant is the rig's own, rigSettings(): a
// simulator.spread in `yaml` becomes 0, since the rig is drawn already). Throws
// std::runtime_error when `yaml` is not a YAML mapping.
std::string identifiedConfigYaml(const std::string& yaml, const FlexibleJointParams& estimate,
                                 const FlexibleJointParams& true_plant);

}  // namespace flexarm::identifier
