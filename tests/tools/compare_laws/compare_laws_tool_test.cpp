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
  ASSERT_EQ(j["laws"].size(), 4u);
  const char* names[] = {"norm_optimal", "heuristic", "gradient", "constrained"};
  for (std::size_t i = 0; i < 4; ++i) {
    const nlohmann::json& l = j["laws"][i];
    SCOPED_TRACE(names[i]);
    EXPECT_EQ(l["law"], names[i]);
    for (const char* key : {"converged", "iterations_to_converge", "final_ratio", "final_rms",
                            "max_abs_u", "trials_used", "mismatch", "clamped_learning"})
      EXPECT_TRUE(l.contains(key)) << key;
    EXPECT_TRUE(l["converged"].get<bool>());
    EXPECT_EQ(l["trials_used"].get<int>(), 6);
    EXPECT_EQ(l["clamped_learning"].get<int>(), 0);  // paper.yaml's 10 V never binds
    EXPECT_EQ(l["max_error"].size(), 6u);
    ASSERT_EQ(l["mismatch"].size(), 2u);
    EXPECT_DOUBLE_EQ(l["mismatch"][1]["scale"].get<double>(), 1.5);
    EXPECT_TRUE(l["mismatch"][1].contains("final_ratio"));
    EXPECT_TRUE(l["mismatch"][1].contains("converged"));
    EXPECT_TRUE(l["mismatch"][1]["verdict_agrees"].get<bool>());
    // A verdict for the linear laws; none for the constrained one (null).
    EXPECT_EQ(l["mismatch"][1]["frequency_holds"].is_null(), i == 3);
  }
  // paper.yaml has no ilc.model_free: the law has no step, so it is left out, said so.
  ASSERT_EQ(j["skipped"].size(), 1u);
  EXPECT_EQ(j["skipped"][0]["law"], "model_free");
  EXPECT_NE(j["skipped"][0]["reason"].get<std::string>().find("--model-free-step"),
            std::string::npos);
}

// With a step the model-free law is compared too: 2 K + 1 trials, no frequency verdict; asked
// for without a step, it is an error naming the option.
TEST(CompareLawsTool, ModelFreeLawWithAStep) {
  Result r = runTool("--json --iterations 5 --scales 1.5 --model-free-step 144.5");
  ASSERT_EQ(r.status, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["laws"].size(), 5u);
  EXPECT_EQ(j["skipped"].size(), 0u);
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
  r = runTool("--laws model_free");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--laws: model_free: no step"), std::string::npos) << r.out;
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
