#include "identifier/identification_report.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "identification/prbs_signal.hpp"
#include "model/rig_simulator.hpp"
#include "model/rig_spread.hpp"

namespace flexarm::identifier {
namespace {

std::string paperYaml() {
  std::ifstream in(FLEXARM_SOURCE_DIR "/deploy/config/paper.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

FlexibleJointParams someEstimate() {
  FlexibleJointParams p;
  p.Ja = 0.09927123456789012;
  p.k = 35.16659;
  p.b = 0.0925512;
  p.f = 0.0726699;
  p.ktau = 0.1215512;
  return p;
}

// An ideal-rig record (exact ZOH of the paper's plant) of 400 samples.
IdentificationData idealRecord() {
  SimulatorSettings s;
  s.imperfections = false;
  RigSimulator sim(s, 0.016);
  PrbsSignal prbs(PrbsSpec{1.0, 0.3, 1});
  IdentificationData d;
  d.T = 0.016;
  d.u.resize(400);
  d.y.resize(400);
  for (int t = 0; t < 400; ++t) {
    d.y(t) = sim.measure().theta_m;
    d.u(t) = sim.apply(prbs.next());
  }
  return d;
}

TEST(IdentificationReport, InitialGuessScalesThePhysicalParameters) {
  ExperimentConfig cfg = parseExperimentConfig(paperYaml());
  cfg.identification.initial_guess_scale = 0.5;
  const FlexibleJointParams p = initialGuess(cfg);
  EXPECT_DOUBLE_EQ(p.Ja, 0.5 * cfg.model.Ja);
  EXPECT_DOUBLE_EQ(p.ktau, 0.5 * cfg.model.ktau);
  EXPECT_EQ(p.Jm, cfg.model.Jm);
  EXPECT_EQ(p.r, cfg.model.r);
  cfg.identification.focus = "simulation";
  EXPECT_EQ(identificationOptions(cfg).pem.focus, PemFocus::kSimulation);
}

// The model section is a drop-in: put in place of paper.yaml's model line, the config parses
// to the same numbers (17 significant digits round-trip a double).
TEST(IdentificationReport, ModelYamlIsADropInForTheConfig) {
  const FlexibleJointParams p = someEstimate();
  const std::string section = modelYaml(p, "first line\nsecond line");
  EXPECT_EQ(section.rfind("# first line\n# second line\nmodel: {", 0), 0u) << section;
  const std::string yaml = std::regex_replace(paperYaml(), std::regex("model: +\\{[^}]*\\}"),
                                              section, std::regex_constants::format_first_only);
  const ExperimentConfig cfg = parseExperimentConfig(yaml);
  EXPECT_EQ(cfg.model.Ja, p.Ja);
  EXPECT_EQ(cfg.model.k, p.k);
  EXPECT_EQ(cfg.model.b, p.b);
  EXPECT_EQ(cfg.model.f, p.f);
  EXPECT_EQ(cfg.model.ktau, p.ktau);
  EXPECT_EQ(cfg.model.Jm, p.Jm);
}

// The identified config designs on the estimate while the simulator keeps the true plant;
// everything else is the original config.
TEST(IdentificationReport, IdentifiedConfigKeepsTheTruePlantInTheSimulator) {
  const ExperimentConfig original = parseExperimentConfig(paperYaml());
  const FlexibleJointParams est = someEstimate();
  const ExperimentConfig cfg =
      parseExperimentConfig(identifiedConfigYaml(paperYaml(), est, original.simulator.plant));
  EXPECT_EQ(cfg.model.Ja, est.Ja);
  EXPECT_EQ(cfg.model.ktau, est.ktau);
  EXPECT_EQ(cfg.simulator.plant.Ja, original.model.Ja);
  EXPECT_EQ(cfg.simulator.plant.k, original.model.k);
  EXPECT_EQ(cfg.simulator.plant.r, original.model.r);
  EXPECT_EQ(cfg.simulator.coulomb_friction, original.simulator.coulomb_friction);
  EXPECT_EQ(cfg.simulator.imperfections, original.simulator.imperfections);
  EXPECT_EQ(cfg.ilc.lambda, original.ilc.lambda);
  EXPECT_EQ(cfg.sample_time, original.sample_time);
  EXPECT_EQ(cfg.identification.mode, original.identification.mode);
  // Without a simulator section the section is created.
  const std::string minimal =
      std::regex_replace(paperYaml(), std::regex("\\nsimulator:\\n(  .*\\n)+"), "\n");
  ASSERT_EQ(minimal.find("simulator:"), std::string::npos);
  const ExperimentConfig m =
      parseExperimentConfig(identifiedConfigYaml(minimal, est, original.model));
  EXPECT_EQ(m.simulator.plant.k, original.model.k);
  EXPECT_EQ(m.model.k, est.k);
  EXPECT_THROW(identifiedConfigYaml("- a\n- b\n", est, est), std::runtime_error);
}

// A lab whose rigs differ: the identified config of rig 3 holds rig 3's drawn plant and
// spread 0, so the rig it describes is rig 3 for every reader, and a plant started on it as
// rig 3 (rigSettings) simulates that very plant with rig 3's seed.
TEST(IdentificationReport, IdentifiedConfigOfARigHoldsItsDrawnPlantAndNoSpread) {
  const std::string yaml = std::regex_replace(paperYaml(), std::regex("imperfections: true"),
                                              "imperfections: true\n  spread: 0.1",
                                              std::regex_constants::format_first_only);
  const ExperimentConfig original = parseExperimentConfig(yaml);
  ASSERT_EQ(original.simulator.spread, 0.1);
  const SimulatorSettings rig3 = rigSettings(original.simulator, 3);
  ASSERT_NE(rig3.plant.k, original.simulator.plant.k);
  const ExperimentConfig cfg =
      parseExperimentConfig(identifiedConfigYaml(yaml, someEstimate(), rig3.plant));
  EXPECT_EQ(cfg.simulator.spread, 0.0);
  EXPECT_EQ(cfg.simulator.plant.k, rig3.plant.k);
  const SimulatorSettings again = rigSettings(cfg.simulator, 3);
  EXPECT_EQ(again.plant.Ja, rig3.plant.Ja);
  EXPECT_EQ(again.plant.b, rig3.plant.b);
  EXPECT_EQ(again.seed, rig3.seed);
}

// The JSON contract of tools/lab identify --json: Ja, k, b, f, ktau numbers, std with the same
// keys, fit_percent; on an ideal-rig record the estimate is the paper's plant.
TEST(IdentificationReport, JsonHasTheContractKeys) {
  const ExperimentConfig cfg = parseExperimentConfig(paperYaml());
  const IdentificationResult r = identify(cfg, idealRecord());
  const nlohmann::json j = toJson(r, initialGuess(cfg), 0.25);
  for (const char* key : {"Ja", "k", "b", "f", "ktau"}) {
    ASSERT_TRUE(j[key].is_number()) << key;
    ASSERT_TRUE(j["std"][key].is_number()) << key;
  }
  EXPECT_NEAR(j["Ja"].get<double>(), cfg.model.Ja, 1e-6 * cfg.model.Ja);
  EXPECT_NEAR(j["ktau"].get<double>(), cfg.model.ktau, 1e-6 * cfg.model.ktau);
  EXPECT_NEAR(j["fit_percent"].get<double>(), 100.0, 1e-6);
  EXPECT_EQ(j["focus"], "prediction");
  EXPECT_EQ(j["sample_time"].get<double>(), 0.016);
  EXPECT_EQ(j["samples"]["estimation"], 200);
  EXPECT_EQ(j["bode"]["omega"].size(), 200u);
  EXPECT_EQ(j["bode"]["arm"]["phase_deg"].size(), 200u);
  EXPECT_EQ(j["validation"]["first_sample"], 200);
  EXPECT_EQ(j["validation"]["simulated"].size(), 200u);
  EXPECT_EQ(j["validation"]["x0"].size(), 4u);
  EXPECT_EQ(j["whiteness"]["max_lag"], 25);
  EXPECT_EQ(j["cross_correlation"]["first_lag"], 0);
  EXPECT_EQ(j["elapsed_s"].get<double>(), 0.25);
  EXPECT_TRUE(j["minimiser"]["converged"].get<bool>());

  const FlexibleJointParams truth = cfg.model;
  const std::string text = formatReport(r, initialGuess(cfg), &truth, 0.25);
  EXPECT_NE(text.find("validation fit 100.00 %"), std::string::npos) << text;
  EXPECT_NE(text.find("+0.00%"), std::string::npos) << text;
  EXPECT_NE(text.find("true"), std::string::npos) << text;
  EXPECT_EQ(formatReport(r, initialGuess(cfg), nullptr, 0.25).find("true"), std::string::npos);
}

}  // namespace
}  // namespace flexarm::identifier
