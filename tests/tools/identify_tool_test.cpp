// flexarm-identify as a user runs it (tools/lab identify): a CSV record made in-test from the
// rig simulator gives the estimate and its JSON contract; malformed records are refused with
// exit status 2, the line number and the reason.
#include <gtest/gtest.h>

#include "e2e_support.hpp"
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "config/experiment_config.hpp"
#include "identification/io_data.hpp"
#include "identification/prbs_signal.hpp"
#include "model/rig_simulator.hpp"

namespace fs = std::filesystem;

namespace flexarm {
namespace {

using Result = flexarm::e2e::CommandResult;

Result runTool(const std::string& args) {
  return flexarm::e2e::runCommand(std::string(FLEXARM_BIN_DIR) + "/flexarm-identify " + args);
}

fs::path dir() {
  const fs::path d = fs::path(::testing::TempDir()) / "flexarm_identify_tool";
  fs::create_directories(d);
  return d;
}

// 100 s of the paper.yaml identification experiment on the simulated rig (default
// imperfections), as CSV lines after the header.
const std::string& recordCsv() {
  static const std::string text = [] {
    const ExperimentConfig cfg = loadExperimentConfig(FLEXARM_SOURCE_DIR "/deploy/config/paper.yaml");
    RigSimulator sim(cfg.simulator, cfg.sample_time);
    sim.reset(kIdentificationTrial);
    PrbsSignal prbs(PrbsSpec{cfg.identification.amplitude, cfg.identification.change_probability,
                             cfg.identification.seed});
    IdentificationData d;
    d.T = cfg.sample_time;
    d.u.resize(6250);
    d.y.resize(6250);
    for (int t = 0; t < 6250; ++t) {
      d.y(t) = sim.measure().theta_m;
      d.u(t) = sim.apply(prbs.next());
    }
    std::ostringstream out;
    writeIdentificationCsv(out, d);
    return out.str();
  }();
  return text;
}

fs::path writeCsv(const std::string& name, const std::string& text) {
  const fs::path p = dir() / (name + ".csv");
  std::ofstream(p) << text;
  return p;
}

// Replaces line `line` (1-based; the header is line 1) of the record.
std::string withLine(int line, const std::string& with) {
  std::istringstream in(recordCsv());
  std::ostringstream out;
  std::string l;
  for (int i = 1; std::getline(in, l); ++i) out << (i == line ? with : l) << "\n";
  return out.str();
}

// The header and the first `samples` samples of the record.
std::string firstSamples(int samples) {
  std::istringstream in(recordCsv());
  std::ostringstream out;
  std::string l;
  for (int i = 0; i <= samples && std::getline(in, l); ++i) out << l << "\n";
  return out.str();
}

TEST(IdentifyTool, EstimatesFromACsvAndWritesTheModel) {
  const fs::path csv = writeCsv("record", recordCsv());
  const fs::path model = dir() / "model.yaml";
  fs::remove(model);
  const Result r = runTool("--data " + csv.string() + " --json --out " + model.string());
  ASSERT_EQ(r.status, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out, nullptr, false);
  ASSERT_TRUE(j.is_object()) << r.out;
  const FlexibleJointParams truth{};
  const std::pair<const char*, double> keys[] = {
      {"Ja", truth.Ja}, {"k", truth.k}, {"b", truth.b}, {"f", truth.f}, {"ktau", truth.ktau}};
  for (const auto& [key, value] : keys) {
    ASSERT_TRUE(j[key].is_number()) << key;
    ASSERT_TRUE(j["std"][key].is_number()) << key;
    EXPECT_LT(std::abs(j[key].get<double>() / value - 1.0), std::string(key) == "b" ? 0.25 : 0.05)
        << key;
  }
  EXPECT_GE(j["fit_percent"].get<double>(), 90.0);
  ASSERT_TRUE(fs::exists(model));
  std::ifstream in(model);
  const std::string section((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(section.find("model: {Ja: "), std::string::npos) << section;

  const Result text = runTool("--data " + csv.string());
  ASSERT_EQ(text.status, 0) << text.out;
  EXPECT_NE(text.out.find("validation fit"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("residual whiteness"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("input-residual correlation"), std::string::npos) << text.out;
}

TEST(IdentifyTool, MalformedRecordsAreRefusedWithLineAndReason) {
  struct Case {
    const char* name;
    std::string text;
    std::string expected;  // "<file>:<line>: <reason>" after the file name
  };
  const Case cases[] = {
      {"missing_column", withLine(1, "t,u,angle"), ":1: missing column 'theta_m'"},
      {"non_numeric", withLine(40, "0.624,1.0.0,0.1"), ":40: column 'u': '1.0.0' is not a number"},
      {"nan", withLine(41, "0.64,3,nan"), ":41: column 'theta_m' is not finite ('nan')"},
      {"non_uniform", withLine(42, "0.6601,3,0.1"), ":42: non-uniform sampling"},
      {"too_few", firstSamples(100), ":101: too few samples: 100"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path p = writeCsv(c.name, c.text);
    const Result r = runTool("--data " + p.string());
    EXPECT_EQ(r.status, 2) << r.out;
    EXPECT_NE(r.out.find(p.string() + c.expected), std::string::npos) << r.out;
  }
  const Result missing = runTool("--db " + (dir() / "none.db").string());
  EXPECT_EQ(missing.status, 2) << missing.out;
  EXPECT_NE(missing.out.find("no such file"), std::string::npos) << missing.out;
  EXPECT_EQ(runTool("").status, 2);
}

}  // namespace
}  // namespace flexarm
