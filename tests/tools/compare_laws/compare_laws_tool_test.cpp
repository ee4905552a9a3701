// flexarm-compare-laws as a user runs it: the JSON of the contract, the table, and a
// bad option or config exits with 2 naming it.
#include <gtest/gtest.h>

#include <string>

#include "e2e_support.hpp"

namespace {

using Result = flexarm::e2e::CommandResult;

Result runTool(const std::string& args) {
  return flexarm::e2e::runCommand(std::string(FLEXARM_BIN_DIR) + "/flexarm-compare-laws " + args);
}

TEST(CompareLawsTool, JsonHasEveryKeyOfEveryLaw) {
  const Result r = runTool("--json --iterations 5 --scales 0.5,1.5");
  ASSERT_EQ(r.status, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["laws"].size(), 5u);
  const char* names[] = {"norm_optimal", "heuristic", "gradient", "constrained", "model_free"};
  for (std::size_t i = 0; i < 5; ++i) {
    const nlohmann::json& l = j["laws"][i];
    SCOPED_TRACE(names[i]);
    EXPECT_EQ(l["law"], names[i]);
    for (const char* key : {"converged", "iterations_to_converge", "final_ratio", "final_rms",
                            "max_abs_u", "trials_used", "mismatch", "clamped_learning"})
      EXPECT_TRUE(l.contains(key)) << key;
    EXPECT_TRUE(l["converged"].get<bool>());
    EXPECT_EQ(l["trials_used"].get<int>(), i == 4 ? 11 : 6);  // model_free: 2 K + 1
    EXPECT_EQ(l["clamped_learning"].get<int>(), 0);  // paper.yaml's 10 V never binds
    EXPECT_EQ(l["max_error"].size(), 6u);
    ASSERT_EQ(l["mismatch"].size(), 2u);
    EXPECT_DOUBLE_EQ(l["mismatch"][1]["scale"].get<double>(), 1.5);
    EXPECT_TRUE(l["mismatch"][1].contains("final_ratio"));
    EXPECT_TRUE(l["mismatch"][1].contains("converged"));
    EXPECT_TRUE(l["mismatch"][1]["verdict_agrees"].get<bool>());
    // A verdict for the linear laws; none for the constrained and model-free ones (null).
    EXPECT_EQ(l["mismatch"][1]["frequency_holds"].is_null(), i >= 3);
  }
  // paper.yaml has no ilc.model_free: the comparison gives the law the gradient law's
  // automatic step of the design model (144.5 on paper.yaml, as tools/lab design prints it).
  EXPECT_NEAR(j["model_free_step"].get<double>(), 144.5, 0.05);
  EXPECT_DOUBLE_EQ(j["model_free_probe"].get<double>(), 0.5);
  EXPECT_NE(j["model_free_step_source"].get<std::string>().find("lambda_max"), std::string::npos);
}

// With a step given the model-free law takes it: 2 K + 1 trials, no frequency verdict; a bad
// step is an error naming the option.
TEST(CompareLawsTool, ModelFreeLawWithAStep) {
  Result r = runTool("--json --iterations 5 --scales 1.5 --model-free-step 144.5");
  ASSERT_EQ(r.status, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["laws"].size(), 5u);
  EXPECT_DOUBLE_EQ(j["model_free_step"].get<double>(), 144.5);
  EXPECT_EQ(j["model_free_step_source"], "--model-free-step");
  const nlohmann::json& l = j["laws"][4];
  EXPECT_EQ(l["law"], "model_free");
  EXPECT_EQ(l["trials_used"].get<int>(), 11);
  EXPECT_EQ(l["max_error"].size(), 6u);
  EXPECT_TRUE(l["converged"].get<bool>());
  EXPECT_TRUE(l["mismatch"][0]["frequency_holds"].is_null());
  EXPECT_TRUE(l["mismatch"][0]["verdict_agrees"].get<bool>());

  r = runTool(
      "--iterations 2 --laws model_free --scales 1 --model-free-step 100 "
      "--model-free-probe 0.25");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("model_free"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" 5 "), std::string::npos) << r.out;  // trials: 2 K + 1
  EXPECT_NE(r.out.find("model_free: step 100 (--model-free-step), probe 0.25 V"), std::string::npos)
      << r.out;
  r = runTool("--model-free-step -1");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--model-free-step"), std::string::npos) << r.out;
}

TEST(CompareLawsTool, TableAndBadOptions) {
  Result r = runTool("--iterations 2 --laws heuristic --scales 1");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("heuristic"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("norm_optimal "), std::string::npos) << r.out;
  r = runTool("--laws heuristic,newton");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--laws: unknown law 'newton'"), std::string::npos) << r.out;
  r = runTool("--scales 1,-0.5");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--scales"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("-0.5"), std::string::npos) << r.out;
  r = runTool("--config /nonexistent/flexarm.yaml");
  EXPECT_EQ(r.status, 2) << r.out;
}

}  // namespace
