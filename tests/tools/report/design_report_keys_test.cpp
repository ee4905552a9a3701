// The keys flexarm-design --json adds for the results report (tools/report): the sampled
// reference, the model and the true plant with their Bode data, the ILC and estimator settings.
// The expected values come from the library functions the tool is meant to call on the config
// (sampleSCurve, bodeData, estimatorParams), so the test checks the tool's wiring: which model
// goes where, on which grid, in which units.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>

#include "config/experiment_config.hpp"
#include "identification/model_validation.hpp"
#include "reference/s_curve.hpp"

namespace flexarm {
namespace {

const std::string kPaper = std::string(FLEXARM_SOURCE_DIR) + "/deploy/config/paper.yaml";

std::string runDesign(const std::string& config, int& status) {
  const std::string cmd =
      std::string(FLEXARM_BIN_DIR) + "/flexarm-design --json --config " + config + " 2>&1";
  std::string out;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return out;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) out.append(buf.data(), n);
  const int raw = pclose(pipe);
  status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return out;
}

Eigen::VectorXd vectorOf(const nlohmann::json& j) {
  Eigen::VectorXd v(j.size());
  for (std::size_t i = 0; i < j.size(); ++i) v(static_cast<Eigen::Index>(i)) = j[i].get<double>();
  return v;
}

double relDiff(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  if (a.size() != b.size()) return INFINITY;
  return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff();
}

// A config whose true plant has a stiffer spring and lighter arm than the model, so the two
// Bode curves differ and a swap would be seen.
std::string writeMismatchedConfig() {
  std::ifstream in(kPaper);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string anchor = "simulator:\n";
  text.replace(text.find(anchor), anchor.size(), anchor + "  model: {k: 42.0, Ja: 0.08}\n");
  const std::string path = ::testing::TempDir() + "/design_report_keys.yaml";
  std::ofstream(path) << text;
  return path;
}

TEST(DesignReportKeys, ReferenceBodeAndSettingsFollowTheConfig) {
  const std::string path = writeMismatchedConfig();
  int status = -1;
  const std::string out = runDesign(path, status);
  ASSERT_EQ(status, 0) << out;
  const nlohmann::json j = nlohmann::json::parse(out);
  const ExperimentConfig cfg = loadExperimentConfig(path);
  ASSERT_EQ(cfg.simulator.plant.k, 42.0);

  // Reference r(0..N): 1e-15 relative (the same computation, printed at full precision).
  const SCurve ref = sampleSCurve(cfg.reference, cfg.sample_time);
  EXPECT_LT(relDiff(vectorOf(j["reference"]), ref.angle), 1e-15);

  // Bode grid: 300 points, 0.5 rad/s to pi/T (the Nyquist frequency).
  const Eigen::VectorXd w = vectorOf(j["bode"]["omega"]);
  ASSERT_EQ(w.size(), 300);
  EXPECT_DOUBLE_EQ(w(0), 0.5);
  EXPECT_NEAR(w(w.size() - 1), M_PI / cfg.sample_time, 1e-9);
  const BodeData model = bodeData(cfg.model, cfg.sample_time, w);
  const BodeData truth = bodeData(cfg.simulator.plant, cfg.sample_time, w);
  const auto& jm = j["bode"]["model"];
  const auto& jt = j["bode"]["true_plant"];
  EXPECT_LT(relDiff(vectorOf(jm["magnitude_motor"]), model.magnitude_motor), 1e-12);
  EXPECT_LT(relDiff(vectorOf(jm["phase_motor"]), model.phase_motor), 1e-12);
  EXPECT_LT(relDiff(vectorOf(jm["magnitude_arm"]), model.magnitude_arm), 1e-12);
  EXPECT_LT(relDiff(vectorOf(jt["magnitude_motor"]), truth.magnitude_motor), 1e-12);
  EXPECT_LT(relDiff(vectorOf(jt["phase_arm"]), truth.phase_arm), 1e-12);
  // The two differ (the flexible mode moves from sqrt(35.1/0.0991) to sqrt(42/0.08) rad/s).
  // Per point: somewhere near the modes the two differ by more than a factor 2.
  const Eigen::VectorXd ratio = vectorOf(jm["magnitude_motor"]).cwiseQuotient(truth.magnitude_motor);
  EXPECT_GT(ratio.maxCoeff() / ratio.minCoeff(), 2.0);

  EXPECT_EQ(j["model"]["k"].get<double>(), cfg.model.k);
  EXPECT_EQ(j["true_plant"]["k"].get<double>(), 42.0);
  EXPECT_EQ(j["true_plant"]["Ja"].get<double>(), 0.08);
  EXPECT_EQ(j["true_plant"]["b"].get<double>(), cfg.model.b);  // defaults to the model's
  EXPECT_EQ(j["ilc"]["lambda"].get<double>(), cfg.ilc.lambda);
  EXPECT_EQ(j["ilc"]["rho"].get<double>(), cfg.ilc.rho);
  EXPECT_EQ(j["ilc"]["solver"].get<std::string>(), ilcSolverName(cfg.ilc.solver));
  const ArmEstimatorParams ep = estimatorParams(cfg);
  EXPECT_EQ(j["estimator"]["kind"].get<std::string>(), cfg.estimator.kind);
  EXPECT_EQ(j["estimator"]["Ja"].get<double>(), ep.Ja);
  EXPECT_EQ(j["estimator"]["R2"].get<double>(), ep.R2);
}

}  // namespace
}  // namespace flexarm
