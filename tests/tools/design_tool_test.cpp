// The design tool as a user runs it: `flexarm-design --json` must reproduce the reference
// numbers of tests/data/paper_setup.json (Octave); a bad config must exit with status 2 and name
// the key.
#include <gtest/gtest.h>

#include "e2e_support.hpp"

#include <array>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>

#include "../common/identification/rig_data.hpp"
#include "config/experiment_config.hpp"
#include "identification/io_data.hpp"
#include "reference_data.hpp"

namespace flexarm {
namespace {

using test::matrixOf;
using test::referenceData;
using test::relativeError;
using test::vectorOf;

using Result = flexarm::e2e::CommandResult;

Result runTool(const std::string& args) {
  return flexarm::e2e::runCommand(std::string(FLEXARM_BIN_DIR) + "/flexarm-design " + args);
}

const std::string kPaper = std::string(FLEXARM_SOURCE_DIR) + "/deploy/config/paper.yaml";

TEST(DesignTool, JsonReproducesTheReference) {
  const Result r = runTool("--json --config " + kPaper);
  ASSERT_EQ(r.status, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  const auto& ref = referenceData();
  // 1e-9 relative per entry: Ad, Bd, K, Nbar, L and the impulse coefficients.
  EXPECT_LT(relativeError(matrixOf(j["Ad"]), matrixOf(ref["Ad"])), 1e-9);
  EXPECT_LT(relativeError(vectorOf(j["Bd"]), vectorOf(ref["Bd"])), 1e-9);
  EXPECT_LT(relativeError(vectorOf(j["lqr_gain"]), vectorOf(ref["lqg"]["K"])), 1e-9);
  EXPECT_NEAR(j["nbar"].get<double>() / ref["lqg"]["Nbar"].get<double>(), 1.0, 1e-9);
  EXPECT_LT(relativeError(vectorOf(j["kalman_gain"]), vectorOf(ref["lqg"]["L_predictor"])), 1e-9);
  const Eigen::VectorXd h = vectorOf(j["impulse_u_to_arm"]);
  ASSERT_EQ(h.size(), 20);
  EXPECT_LT(relativeError(h.head(10), vectorOf(ref["impulse"]["h_uilc_to_theta_a"])), 1e-9);
  // 1e-6 relative: the nominal predicted max|e_k| curve, k = 0..20, and max|e0|. paper.yaml
  // gives lambda and rho to 11 digits, which moves these by about 1e-11.
  const Eigen::VectorXd pred = vectorOf(j["predicted_max_error"]);
  const Eigen::VectorXd want = vectorOf(ref["cases"][0]["emax"]);
  ASSERT_EQ(pred.size(), want.size());
  EXPECT_LT(relativeError(pred, want), 1e-6);
  EXPECT_NEAR(pred(0) / ref["no_ilc"]["emax"].get<double>(), 1.0, 1e-6);
  EXPECT_NEAR(j["spectral_radius"].get<double>(), ref["cases"][0]["spectral_radius"].get<double>(),
              1e-8);
}

TEST(DesignTool, TableIsReadable) {
  const Result r = runTool("--config " + kPaper);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("spectral_radius"), std::string::npos);
  EXPECT_NE(r.out.find("lqr_gain"), std::string::npos);
  EXPECT_NE(r.out.find("3.929%"), std::string::npos) << r.out;  // ratio at k = 5
}

std::string editedPaper(const std::string& name, const std::string& from, const std::string& to) {
  const std::string path = ::testing::TempDir() + "/" + name + ".yaml";
  std::ifstream in(kPaper);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t at = text.find(from);
  if (at == std::string::npos)
    ADD_FAILURE() << "'" << from << "' not in paper.yaml";
  else
    text.replace(at, from.size(), to);
  std::ofstream(path) << text;
  return path;
}

// The frequency-domain condition of the law. For the report's norm-optimal law on the model
// the factor is lambda / (rho + lambda + |G|^2) (frequency_condition.hpp), whose supremum
// lambda / (rho + lambda) = 1 / 1.1 (paper.yaml has rho = lambda / 10) is approached where |G|
// is smallest, at the Nyquist frequency 31.25 Hz. Tolerance 1e-4: |G|^2 there is 4e-6 of
// lambda. The gradient law's keys, and a true plant that differs from the model.
TEST(DesignTool, JsonHasTheFrequencyCondition) {
  Result r = runTool("--json --config " + kPaper);
  ASSERT_EQ(r.status, 0) << r.out;
  nlohmann::json j = nlohmann::json::parse(r.out);
  const nlohmann::json& fc = j["frequency_condition"];
  ASSERT_TRUE(fc.is_object()) << r.out.substr(0, 2000);
  EXPECT_EQ(fc["frequency_hz"].size(), fc["model"]["factor"].size());
  EXPECT_NEAR(fc["model"]["max"].get<double>(), 1.0 / 1.1, 1e-4);
  EXPECT_GT(fc["model"]["at_hz"].get<double>(), 25.0);
  EXPECT_TRUE(fc["model"]["holds"].get<bool>());
  EXPECT_EQ(fc["true_plant"]["factor"], fc["model"]["factor"]);  // paper.yaml: plant = model
  // A stiffer true arm (k 30 against the model's): the same law, another G, another factor.
  r = runTool("--json --config " +
              editedPaper("stiff", "\nsimulator:\n", "\nsimulator:\n  model: {k: 30.0}\n"));
  ASSERT_EQ(r.status, 0) << r.out;
  j = nlohmann::json::parse(r.out);
  EXPECT_NE(j["frequency_condition"]["true_plant"]["factor"],
            j["frequency_condition"]["model"]["factor"]);

  r = runTool("--json --config " +
              editedPaper("gradient", "iterations: 20}", "iterations: 20, law: gradient}"));
  ASSERT_EQ(r.status, 0) << r.out;
  j = nlohmann::json::parse(r.out);
  const nlohmann::json& g = j["ilc"]["gradient"];
  EXPECT_TRUE(g["automatic"].get<bool>());
  EXPECT_DOUBLE_EQ(g["step"].get<double>(), 1.0 / g["hessian_lambda_max"].get<double>());
  EXPECT_DOUBLE_EQ(g["monotone_bound"].get<double>(), 2.0 * g["step"].get<double>());
  EXPECT_TRUE(j["frequency_condition"]["model"]["holds"].get<bool>());

  // The constrained law: no operator; the analysis is its criterion's (norm_optimal), said so.
  const std::string constrained =
      editedPaper("constrained", "iterations: 20}", "iterations: 20, law: constrained}");
  r = runTool("--json --config " + constrained);
  ASSERT_EQ(r.status, 0) << r.out;
  j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j["linear_operator"].get<bool>());
  EXPECT_EQ(j["analysis_law"], "norm_optimal");
  EXPECT_DOUBLE_EQ(j["ilc"]["constrained"]["u_limit"].get<double>(), 0.97 * 10.0);
  EXPECT_DOUBLE_EQ(j["ilc"]["constrained"]["ilc_limit"].get<double>(), 0.97 * 10.0);
  r = runTool("--config " + constrained);
  EXPECT_NE(r.out.find("nonlinear: no operator"), std::string::npos) << r.out;

  // The model-free law: no operator and no model; the analysis is the gradient law's with the
  // same step (what the law is on a noise-free rig equal to the model), said so.
  const std::string model_free =
      editedPaper("model_free", "iterations: 20}",
                  "iterations: 20, law: model_free, model_free: {step: 100, probe: 0.25}}");
  r = runTool("--json --config " + model_free);
  ASSERT_EQ(r.status, 0) << r.out;
  j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j["linear_operator"].get<bool>());
  EXPECT_EQ(j["analysis_law"], "gradient");
  EXPECT_EQ(j["ilc"]["law"], "model_free");
  EXPECT_FALSE(j["ilc"]["model_free"]["uses_model"].get<bool>());
  EXPECT_DOUBLE_EQ(j["ilc"]["model_free"]["step"].get<double>(), 100.0);
  EXPECT_DOUBLE_EQ(j["ilc"]["model_free"]["probe"].get<double>(), 0.25);
  EXPECT_EQ(j["ilc"]["model_free"]["trials_per_iteration"].get<int>(), 2);
  r = runTool("--config " + model_free);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("model_free law"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("uses no model"), std::string::npos) << r.out;

  // The heuristic law without lead and with a high gain: violated (the design test's
  // divergent case), and the table says so.
  const std::string bad =
      editedPaper("heuristic_bad", "iterations: 20}",
                  "iterations: 20, law: heuristic, heuristic: {lead: 0, gain: 20}}");
  r = runTool("--json --config " + bad);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_FALSE(nlohmann::json::parse(r.out)["frequency_condition"]["model"]["holds"].get<bool>());
  r = runTool("--config " + bad);
  EXPECT_NE(r.out.find("VIOLATED"), std::string::npos) << r.out;
}

// The heuristic-law helper (heuristic_design.hpp) on the report's model: a pick that meets
// the margin (its factor checked by the helper's own test against frequency_condition.hpp),
// and none for a margin the grid cannot meet. The pick, measured: gain 14, lead 12, 4 Hz.
TEST(DesignTool, SuggestsAHeuristicLawWithTheMargin) {
  Result r = runTool("--json --config " + kPaper);
  ASSERT_EQ(r.status, 0) << r.out;
  const nlohmann::json s = nlohmann::json::parse(r.out)["heuristic_suggestion"];
  ASSERT_TRUE(s["found"].get<bool>()) << s.dump();
  EXPECT_DOUBLE_EQ(s["margin"].get<double>(), 0.1);
  EXPECT_LE(s["max_factor"].get<double>(), 0.9);
  EXPECT_GT(s["bandwidth_hz"].get<double>(), 0.0);
  EXPECT_LT(s["bandwidth_hz"].get<double>(), s["cutoff_hz"].get<double>());
  EXPECT_EQ(s["order"].get<int>(), 2);
  r = runTool("--json --margin 0.95 --config " + kPaper);
  ASSERT_EQ(r.status, 0) << r.out;
  const nlohmann::json none = nlohmann::json::parse(r.out)["heuristic_suggestion"];
  EXPECT_FALSE(none["found"].get<bool>());
  EXPECT_GT(none["best_max_factor"].get<double>(), 0.05);
  r = runTool("--margin 0.3 --config " + kPaper);
  EXPECT_NE(r.out.find("heuristic law for this model, margin 0.3: ilc: {law: heuristic"),
            std::string::npos)
      << r.out;
}

// 100 s of paper.yaml's identification experiment on the simulated rig (its imperfections),
// written as the identifier writes identification.csv.
std::string recordCsv(const std::string& name, double T) {
  const std::string path = ::testing::TempDir() + "/" + name + ".csv";
  const ExperimentConfig cfg = loadExperimentConfig(kPaper);
  IdentificationData d =
      testing::rigRecord(cfg.simulator, cfg.sample_time, 6250,
                         PrbsSpec{cfg.identification.amplitude,
                                  cfg.identification.change_probability, cfg.identification.seed});
  d.T = T;  // as written: another T makes a record of another sample time
  std::ofstream out(path);
  writeIdentificationCsv(out, d);
  return path;
}

// --identification: the condition also with G measured from a record (Welch, the arm from
// the model, frequency_response_estimate.hpp). paper.yaml's rig is its model, so the measured
// condition of the heuristic law is the model's within 0.01 (measured 0.76265 against 0.76008);
// 6250 samples give 23 segments of 512. A record of another sample time, or a malformed one,
// exits with 2 naming it.
TEST(DesignTool, FrequencyConditionWithGMeasuredFromARecord) {
  const std::string csv = recordCsv("design_record", 0.016);
  const std::string heuristic =
      editedPaper("heuristic_measured", "iterations: 20}", "iterations: 20, law: heuristic}");
  Result r = runTool("--json --config " + heuristic + " --identification " + csv);
  ASSERT_EQ(r.status, 0) << r.out;
  const nlohmann::json fc = nlohmann::json::parse(r.out)["frequency_condition"];
  const nlohmann::json& m = fc["measured"];
  ASSERT_TRUE(m.is_object()) << fc.dump().substr(0, 1000);
  EXPECT_EQ(m["segments"].get<int>(), 23);
  EXPECT_GT(m["coherent_bins"].get<int>(), 100);
  EXPECT_EQ(m["factor"].size(), 256u);
  EXPECT_EQ(m["coherence"].size(), 256u);
  EXPECT_TRUE(m["holds"].get<bool>());
  EXPECT_NEAR(m["max"].get<double>(), fc["model"]["max"].get<double>(), 0.01);
  r = runTool("--config " + heuristic + " --identification " + csv);
  EXPECT_NE(r.out.find("with G from the identification record"), std::string::npos) << r.out;

  r = runTool("--json --config " + kPaper + " --identification " + recordCsv("slow", 0.032));
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("sampled at T = 0.032 s"), std::string::npos) << r.out;
  const std::string bad = ::testing::TempDir() + "/bad_record.csv";
  std::ofstream(bad) << "t,u,theta_m\n0,1,0\n0.016,x,0\n";
  r = runTool("--json --config " + kPaper + " --identification " + bad);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("bad_record.csv:3"), std::string::npos) << r.out;
}

TEST(DesignTool, BadConfigExitsWithTwoNamingTheKey) {
  const std::string path = ::testing::TempDir() + "/bad_design.yaml";
  {
    std::ifstream in(kPaper);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    text.replace(text.find("Jm: 0.0021"), 10, "Jm: -2");
    std::ofstream(path) << text;
  }
  const Result r = runTool("--json --config " + path);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("model.Jm"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("-2"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace flexarm
