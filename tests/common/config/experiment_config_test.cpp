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
  const ExperimentConfig c = loadExperimentConfig(std::string(FLEXARM_SOURCE_DIR) +
                                                  "/deploy/config/paper.yaml");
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
}

TEST(ExperimentConfig, MissingRequiredKeyIsNamed) {
  expectError(edit("b: 0.0924, ", ""), "model.b", "missing");
  expectError(edit("sample_time:  0.016", ""), "sample_time", "missing");
  expectError(edit("iterations: 20", ""), "ilc.iterations", "missing");
}

TEST(ExperimentConfig, WrongTypeIsNamedWithValue) {
  expectError(edit("Ja: 0.0991", "Ja: heavy"), "model.Ja", "'heavy'");
  expectError(edit("iterations: 20", "iterations: 2.5"), "ilc.iterations", "2.5");
  expectError(edit("observer_sees_ilc: false", "observer_sees_ilc: maybe"),
              "lqg.observer_sees_ilc", "'maybe'");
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

TEST(ExperimentConfig, OptionalSectionsAreValidatedToo) {
  expectError(edit("kind: accelerometer", "kind: gyro"), "estimator.kind", "'gyro'");
  expectError(edit("accel_noise_std: 0.05", "accel_noise_std: -1"), "simulator.accel_noise_std",
              ">= 0");
  expectError(edit("imperfections: true", "imperfections: true\n  model: {Ja: 0}"),
              "simulator.model.Ja", "> 0");
}

}  // namespace
}  // namespace flexarm
