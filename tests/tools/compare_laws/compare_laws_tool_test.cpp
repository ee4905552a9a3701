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
