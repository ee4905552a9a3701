#include "config/experiment_config.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

namespace flexarm {
namespace {

std::string paperYaml() {
  std::ifstream in(std::string(FLEXARM_SOURCE_DIR) + "/deploy/config/paper.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Replace the first match of `pattern` in the paper config.
std::string edit(const std::string& pattern, const std::string& replacement) {
  const std::string text = paperYaml();
  const std::string out = std::regex_replace(text, std::regex(pattern), replacement,
                                             std::regex_constants::format_first_only);
  EXPECT_NE(out, text) << "pattern " << pattern << " not found";
  return out;
}

void expectError(const std::string& yaml, const std::string& key, const std::string& fragment) {
  try {
    (void)parseExperimentConfig(yaml);
    FAIL() << "expected ConfigError for " << key;
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), key) << e.what();
    EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(ExperimentConfig, PaperConfigLoads) {
  const ExperimentConfig c =
      loadExperimentConfig(std::string(FLEXARM_SOURCE_DIR) + "/deploy/config/paper.yaml");
  EXPECT_DOUBLE_EQ(c.model.Ja, 0.0991);
  EXPECT_DOUBLE_EQ(c.model.r, 5.0);
  EXPECT_DOUBLE_EQ(c.sample_time, 0.016);
  EXPECT_EQ(c.trialSamples(), 375);
  EXPECT_DOUBLE_EQ(c.lqg.Q(2), 10.0);
  EXPECT_DOUBLE_EQ(c.lqg.sigma_measurement, 0.001);
  EXPECT_FALSE(c.lqg.observer_sees_ilc);
  EXPECT_DOUBLE_EQ(c.ilc.lambda, 0.0023713737);
  EXPECT_EQ(c.ilc.iterations, 20);
  EXPECT_EQ(c.estimator.kind, "accelerometer");
  EXPECT_EQ(c.simulator.motor_counts_per_rev, 4096);
  EXPECT_DOUBLE_EQ(c.simulator.plant.k, 35.1);  // the true plant defaults to the model
}

TEST(ExperimentConfig, UnknownKeyIsNamed) {
  expectError(edit("ktau: 0.122", "ktau: 0.122, kappa: 3"), "model.kappa", "unknown key");
  expectError(paperYaml() + "\nextra_section: 1\n", "extra_section", "unknown key");
  // A key that is not a name (found by fuzz_config: it used to escape as YAML::BadConversion).
  expectError(edit("ktau: 0.122", "ktau: 0.122, [x]: 3"), "model", "a key must be a name");
  expectError(paperYaml() + "\n? {a: 1}\n: 2\n", "(top level)", "a key must be a name");
  // A control character in a key is printed escaped (found by fuzz_config: a NUL cut the
  // message short before the key).
  expectError(paperYaml() + "\n\"bad\\0key\": 1\n", "bad\\x00key", "unknown key");
}

TEST(ExperimentConfig, MissingRequiredKeyIsNamed) {
  expectError(edit("b: 0.0924, ", ""), "model.b", "missing");
  expectError(edit("sample_time:  0.016", ""), "sample_time", "missing");
  expectError(edit("iterations: 20", ""), "ilc.iterations", "missing");
}

TEST(ExperimentConfig, WrongTypeIsNamedWithValue) {
  expectError(edit("Ja: 0.0991", "Ja: heavy"), "model.Ja", "'heavy'");
  expectError(edit("iterations: 20", "iterations: 2.5"), "ilc.iterations", "2.5");
  expectError(edit("observer_sees_ilc: false", "observer_sees_ilc: maybe"), "lqg.observer_sees_ilc",
              "'maybe'");
  expectError(edit("Q: \\[0, 0, 10, 0\\]", "Q: [0, 10]"), "lqg.Q", "4 numbers");
}

TEST(ExperimentConfig, NonPositivePhysicalParameterIsNamedWithValue) {
  expectError(edit("k: 35.1", "k: -35.1"), "model.k", "-35.1");
  expectError(edit("Jm: 0.0021", "Jm: 0"), "model.Jm", "> 0");
  expectError(edit("R: 1,", "R: 0,"), "lqg.R", "> 0");
}

TEST(ExperimentConfig, SampleTimeMustDivideDuration) {
  expectError(edit("sample_time:  0.016", "sample_time: 0.007"), "sample_time", "does not divide");
}

TEST(ExperimentConfig, InvalidYamlAndMissingFile) {
  expectError("model: {Ja: [", "document", "not valid YAML");
  try {
    (void)loadExperimentConfig("/nonexistent/flexarm.yaml");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "file");
    EXPECT_NE(std::string(e.what()).find("/nonexistent/flexarm.yaml"), std::string::npos);
  }
}

// ilc.solver (default riccati) and the per-sample weight windows ilc.we / ilc.wu.
TEST(ExperimentConfig, IlcSolverAndWeightWindows) {
  const auto with = [](const std::string& extra) {
    return edit("iterations: 20\\}", "iterations: 20" + extra + "}");
  };
  EXPECT_EQ(parseExperimentConfig(paperYaml()).ilc.solver, IlcSolver::kRiccati);
  EXPECT_TRUE(parseExperimentConfig(paperYaml()).ilc.we.empty());
  EXPECT_EQ(parseExperimentConfig(with(", solver: lifted")).ilc.solver, IlcSolver::kLifted);
  EXPECT_EQ(parseExperimentConfig(with(", solver: riccati")).ilc.solver, IlcSolver::kRiccati);
  EXPECT_STREQ(ilcSolverName(IlcSolver::kRiccati), "riccati");
  EXPECT_STREQ(ilcSolverName(IlcSolver::kLifted), "lifted");
  const ExperimentConfig c = parseExperimentConfig(
      with(", we: [{from: 0.0, to: 2.5, value: 1.0}, {from: 4.0, to: 6.0, value: 0.5}],"
           " wu: [{from: 5.0, to: 6.0, value: 0.01}]"));
  ASSERT_EQ(c.ilc.we.size(), 2u);
  EXPECT_EQ(c.ilc.we[1].from, 4.0);
  EXPECT_EQ(c.ilc.we[1].to, 6.0);
  EXPECT_EQ(c.ilc.we[1].value, 0.5);
  ASSERT_EQ(c.ilc.wu.size(), 1u);
  EXPECT_EQ(c.ilc.wu[0].value, 0.01);

  expectError(with(", solver: dense"), "ilc.solver", "'dense'");
  expectError(with(", we: 1.0"), "ilc.we", "list");
  expectError(with(", we: []"), "ilc.we", "non-empty");
  expectError(with(", we: [{from: 0, to: 7, value: 1}]"), "ilc.we[0].to", "reference.duration");
  expectError(with(", we: [{from: 2, to: 1, value: 1}]"), "ilc.we[0].to", "> from");
  expectError(with(", wu: [{from: 0, to: 3, value: -1}]"), "ilc.wu[0].value", ">= 0");
  expectError(with(", wu: [{from: 0, to: 3}]"), "ilc.wu[0].value", "missing");
  expectError(with(", we: [{from: 0, to: 3, value: 1, weight: 2}]"), "ilc.we[0].weight",
              "unknown key");
  expectError(with(", we: [{from: 0, to: 3, value: 1}, {from: 2, to: 4, value: 1}]"),
              "ilc.we[1].from", "overlap");
}

// ilc.law (default norm_optimal) and the heuristic law's own section.
TEST(ExperimentConfig, IlcLawAndTheHeuristicSection) {
  const auto with = [](const std::string& extra) {
    return edit("iterations: 20\\}", "iterations: 20" + extra + "}");
  };
  EXPECT_EQ(parseExperimentConfig(paperYaml()).ilc.law, IlcLaw::kNormOptimal);
  EXPECT_STREQ(ilcLawName(IlcLaw::kNormOptimal), "norm_optimal");
  EXPECT_STREQ(ilcLawName(IlcLaw::kHeuristic), "heuristic");
  EXPECT_EQ(parseExperimentConfig(with(", law: norm_optimal")).ilc.law, IlcLaw::kNormOptimal);
  const ExperimentConfig c = parseExperimentConfig(
      with(", law: heuristic, heuristic: {gain: 4, lead: 7, order: 3, cutoff_hz: 6.5}"));
  EXPECT_EQ(c.ilc.law, IlcLaw::kHeuristic);
  EXPECT_EQ(c.ilc.heuristic.gain, 4.0);
  EXPECT_EQ(c.ilc.heuristic.lead, 7);
  EXPECT_EQ(c.ilc.heuristic.filter_order, 3);
  EXPECT_EQ(c.ilc.heuristic.cutoff_hz, 6.5);
  // Without the section, the defaults of HeuristicIlcSettings.
  const ExperimentConfig d = parseExperimentConfig(with(", law: heuristic"));
  EXPECT_EQ(d.ilc.heuristic.gain, HeuristicIlcSettings{}.gain);
  EXPECT_EQ(d.ilc.heuristic.lead, HeuristicIlcSettings{}.lead);

  expectError(with(", law: newton"), "ilc.law", "'newton'");
  expectError(with(", heuristic: {gain: 1}"), "ilc.heuristic", "ilc.law is norm_optimal");
  expectError(with(", law: heuristic, heuristic: {gain: 0}"), "ilc.heuristic.gain", "> 0");
  // N = 375 samples: a lead of at most 374.
  expectError(with(", law: heuristic, heuristic: {lead: 375}"), "ilc.heuristic.lead", "[0, 374]");
  expectError(with(", law: heuristic, heuristic: {lead: 1.5}"), "ilc.heuristic.lead", "integer");
  expectError(with(", law: heuristic, heuristic: {order: 9}"), "ilc.heuristic.order", "[1, 8]");
  // T = 0.016 s: Nyquist 31.25 Hz.
  expectError(with(", law: heuristic, heuristic: {cutoff_hz: 31.25}"), "ilc.heuristic.cutoff_hz",
              "(0, 31.25) Hz");
  expectError(with(", law: heuristic, heuristic: {cut_off: 5}"), "ilc.heuristic.cut_off",
              "unknown key");
}

// The gradient law's section: its step (default 0, automatic), refused under another law.
TEST(ExperimentConfig, TheGradientSection) {
  const auto with = [](const std::string& extra) {
    return edit("iterations: 20\\}", "iterations: 20" + extra + "}");
  };
  EXPECT_STREQ(ilcLawName(IlcLaw::kGradient), "gradient");
  const ExperimentConfig c = parseExperimentConfig(with(", law: gradient, gradient: {step: 0.4}"));
  EXPECT_EQ(c.ilc.law, IlcLaw::kGradient);
  EXPECT_EQ(c.ilc.gradient.step, 0.4);
  EXPECT_EQ(parseExperimentConfig(with(", law: gradient")).ilc.gradient.step, 0.0);
  EXPECT_LT(parseExperimentConfig(with(", law: gradient")).ilc.gradient.rho, 0.0);  // ilc.rho's
  EXPECT_EQ(parseExperimentConfig(with(", law: gradient, gradient: {rho: 0}")).ilc.gradient.rho,
            0.0);
  expectError(with(", law: gradient, gradient: {rho: -1}"), "ilc.gradient.rho", ">= 0");
  expectError(with(", law: gradient, gradient: {step: -1}"), "ilc.gradient.step", ">= 0");
  expectError(with(", law: gradient, gradient: {beta: 1}"), "ilc.gradient.beta", "unknown key");
  expectError(with(", gradient: {step: 1}"), "ilc.gradient", "ilc.law is norm_optimal");
  expectError(with(", law: gradient, heuristic: {gain: 1}"), "ilc.heuristic",
              "ilc.law is gradient");
}

// The constrained law's section: margin, max_iterations, tolerance; refused under another law.
TEST(ExperimentConfig, TheConstrainedSection) {
  const auto with = [](const std::string& extra) {
    return edit("iterations: 20\\}", "iterations: 20" + extra + "}");
  };
  EXPECT_STREQ(ilcLawName(IlcLaw::kConstrained), "constrained");
  const ExperimentConfig c = parseExperimentConfig(with(
      ", law: constrained, constrained: {margin: 0.05, max_iterations: 100, tolerance: 1e-5}"));
  EXPECT_EQ(c.ilc.law, IlcLaw::kConstrained);
  EXPECT_EQ(c.ilc.constrained.margin, 0.05);
  EXPECT_EQ(c.ilc.constrained.max_iterations, 100);
  EXPECT_EQ(c.ilc.constrained.tolerance, 1e-5);
  EXPECT_EQ(parseExperimentConfig(with(", law: constrained")).ilc.constrained.margin, 0.03);
  expectError(with(", law: constrained, constrained: {margin: 0.5}"), "ilc.constrained.margin",
              "[0, 0.5)");
  expectError(with(", law: constrained, constrained: {max_iterations: 0}"),
              "ilc.constrained.max_iterations", "[1, 1000000]");
  expectError(with(", law: constrained, constrained: {tolerance: 0}"), "ilc.constrained.tolerance",
              "(0, 0.1]");
  expectError(with(", law: constrained, constrained: {rho: 1}"), "ilc.constrained.rho",
              "unknown key");
  expectError(with(", constrained: {margin: 0.1}"), "ilc.constrained", "ilc.law is norm_optimal");
  expectError(with(", law: lasso"), "ilc.law", "constrained");
  // The feed-forward's bound in the protocol: u_max unless controller.ilc_max says otherwise.
  EXPECT_EQ(parseExperimentConfig(paperYaml()).controller.ilcLimit(), 10.0);
  const ExperimentConfig wide =
      parseExperimentConfig(edit("du_max: 5.0", "du_max: 5.0, ilc_max: 12"));
  EXPECT_EQ(wide.controller.ilcLimit(), 12.0);
  EXPECT_STREQ(wide.controller.ilcLimitKey(), "controller.ilc_max");
  expectError(edit("du_max: 5.0", "du_max: 5.0, ilc_max: 0"), "controller.ilc_max", "> 0");
}

// The model-free law's section: step (required), probe, rho; refused under another law.
TEST(ExperimentConfig, TheModelFreeSection) {
  const auto with = [](const std::string& extra) {
    return edit("iterations: 20\\}", "iterations: 20" + extra + "}");
  };
  EXPECT_STREQ(ilcLawName(IlcLaw::kModelFree), "model_free");
  const ExperimentConfig c = parseExperimentConfig(
      with(", law: model_free, model_free: {step: 100, probe: 0.25, rho: 1e-4}"));
  EXPECT_EQ(c.ilc.law, IlcLaw::kModelFree);
  EXPECT_EQ(c.ilc.model_free.step, 100.0);
  EXPECT_EQ(c.ilc.model_free.probe, 0.25);
  EXPECT_EQ(c.ilc.model_free.rho, 1e-4);
  // probe and rho default to 0.5 V and 0 (model_free_ilc.hpp).
  const ExperimentConfig d =
      parseExperimentConfig(with(", law: model_free, model_free: {step: 2}"));
  EXPECT_EQ(d.ilc.model_free.step, 2.0);
  EXPECT_EQ(d.ilc.model_free.probe, 0.5);
  EXPECT_EQ(d.ilc.model_free.rho, 0.0);
  // The step is required: the law has no model to pick it from.
  expectError(with(", law: model_free"), "ilc.model_free.step", "required");
  expectError(with(", law: model_free, model_free: {probe: 0.5}"), "ilc.model_free.step",
              "required key is missing");
  // Bad values name the key and the value.
  expectError(with(", law: model_free, model_free: {step: 0}"), "ilc.model_free.step",
              "> 0 (the model-free law has no model to pick it from), got '0'");
  expectError(with(", law: model_free, model_free: {step: -3}"), "ilc.model_free.step", "got '-3'");
  expectError(with(", law: model_free, model_free: {step: .nan}"), "ilc.model_free.step",
              "must be finite");
  expectError(with(", law: model_free, model_free: {step: fast}"), "ilc.model_free.step",
              "expected a number, got");
  expectError(with(", law: model_free, model_free: {step: 1, probe: 0}"), "ilc.model_free.probe",
              "got '0'");
  expectError(with(", law: model_free, model_free: {step: 1, probe: -0.5}"), "ilc.model_free.probe",
              "got '-0.5'");
  expectError(with(", law: model_free, model_free: {step: 1, rho: -1e-3}"), "ilc.model_free.rho",
              ">= 0, got '-1e-3'");
  // An unknown key is named.
  expectError(with(", law: model_free, model_free: {step: 1, alpha: 2}"), "ilc.model_free.alpha",
              "unknown key");
  // The section under another law would be ignored: refused, naming the law.
  expectError(with(", model_free: {step: 1}"), "ilc.model_free", "ilc.law is norm_optimal");
  expectError(with(", law: gradient, model_free: {step: 1}"), "ilc.model_free",
              "ilc.law is gradient");
  expectError(with(", law: constrained, model_free: {step: 1}"), "ilc.model_free",
              "set ilc.law: model_free");
  expectError(with(", law: lasso"), "ilc.law", "model_free");
}

TEST(ExperimentConfig, OptionalSectionsAreValidatedToo) {
  expectError(edit("kind: accelerometer", "kind: gyro"), "estimator.kind", "'gyro'");
  expectError(edit("accel_noise_std: 0.05", "accel_noise_std: -1"), "simulator.accel_noise_std",
              ">= 0");
  expectError(edit("imperfections: true", "imperfections: true\n  model: {Ja: 0}"),
              "simulator.model.Ja", "> 0");
}

// simulator.spread: 0 when absent (every rig the same plant), read when given, and in [0, 1).
TEST(ExperimentConfig, SimulatorSpreadIsReadAndValidated) {
  EXPECT_EQ(parseExperimentConfig(paperYaml()).simulator.spread, 0.0);
  EXPECT_EQ(parseExperimentConfig(edit("imperfections: true", "imperfections: true\n  spread: 0.1"))
                .simulator.spread,
            0.1);
  expectError(edit("imperfections: true", "imperfections: true\n  spread: 1.0"), "simulator.spread",
              "in [0, 1)");
  expectError(edit("imperfections: true", "imperfections: true\n  spread: -0.05"),
              "simulator.spread", "-0.05");
  expectError(edit("imperfections: true", "imperfections: true\n  spread: wide"),
              "simulator.spread", "wide");
}

TEST(ExperimentConfig, ControllerRateLimitIsReadAndValidated) {
  const ExperimentConfig cfg = parseExperimentConfig(
      edit("controller: +\\{u_max: 10.0,", "controller:   {u_max: 10.0, du_max: 0.75,"));
  EXPECT_EQ(cfg.controller.du_max, 0.75);
  EXPECT_EQ(cfg.controller.u_max, 10.0);
  expectError(edit("controller: +\\{u_max: 10.0,", "controller:   {u_max: 10.0, du_max: 0,"),
              "controller.du_max", "> 0");
  expectError(edit("controller: +\\{u_max: 10.0,", "controller:   {u_max: 10.0, du_max: fast,"),
              "controller.du_max", "fast");
}

// The paper config without its identification section (the last one in the file).
std::string withoutIdentification() {
  const std::string yaml = paperYaml();
  const auto at = yaml.find("\nidentification:");
  EXPECT_NE(at, std::string::npos);
  return at == std::string::npos ? yaml : yaml.substr(0, at + 1);
}

TEST(ExperimentConfig, IdentificationDefaultsWhenTheSectionIsAbsent) {
  const ExperimentConfig cfg = parseExperimentConfig(withoutIdentification());
  EXPECT_EQ(cfg.identification.duration, 100.0);
  EXPECT_EQ(cfg.identification.mode, "open_loop");
  EXPECT_EQ(cfg.identification.focus, "prediction");
  EXPECT_EQ(cfg.identification.initial_guess_scale, 1.5);
  EXPECT_EQ(cfg.identificationSamples(), 6250);  // 100 s / 0.016 s
  EXPECT_EQ(kIdentificationTrial, -1);
}

TEST(ExperimentConfig, IdentificationSectionIsReadAndValidated) {
  const std::string base = withoutIdentification() + "\nidentification: ";
  const ExperimentConfig cfg = parseExperimentConfig(
      base +
      "{duration: 48, amplitude: 2.5, change_probability: 0.2, seed: 9, mode: closed_loop, "
      "kp: 0.5, focus: simulation, initial_guess_scale: 1.0}\n");
  EXPECT_EQ(cfg.identification.duration, 48.0);
  EXPECT_EQ(cfg.identification.amplitude, 2.5);
  EXPECT_EQ(cfg.identification.change_probability, 0.2);
  EXPECT_EQ(cfg.identification.seed, 9u);
  EXPECT_EQ(cfg.identification.mode, "closed_loop");
  EXPECT_EQ(cfg.identification.kp, 0.5);
  EXPECT_EQ(cfg.identification.focus, "simulation");
  EXPECT_EQ(cfg.identification.initial_guess_scale, 1.0);
  EXPECT_EQ(cfg.identificationSamples(), 3000);

  expectError(base + "{speed: 1}\n", "identification.speed", "unknown key");
  expectError(base + "{mode: wild}\n", "identification.mode", "'wild'");
  expectError(base + "{focus: both}\n", "identification.focus", "'both'");
  expectError(base + "{amplitude: 0}\n", "identification.amplitude", "> 0");
  expectError(base + "{change_probability: 0}\n", "identification.change_probability", "in (0, 1]");
  expectError(base + "{change_probability: 1.5}\n", "identification.change_probability",
              "in (0, 1]");
  expectError(base + "{mode: closed_loop, kp: 0}\n", "identification.kp", "closed_loop");
  expectError(base + "{initial_guess_scale: -1}\n", "identification.initial_guess_scale", "> 0");
  expectError(base + "{seed: 1.5}\n", "identification.seed", "integer");
  // 100.01 s is not a whole number of 16 ms samples; 2 s is 125 samples, too few to estimate
  // 12 parameters from two halves; 1100 s would need 68750 values per record (IDL bound 65536).
  expectError(base + "{duration: 100.01}\n", "identification.duration", "not a multiple");
  expectError(base + "{duration: 2}\n", "identification.duration", "125 samples");
  expectError(base + "{duration: 1100}\n", "identification.duration", "65536");
}

}  // namespace
}  // namespace flexarm
