// End-to-end: the bridge's page (services/bridge/web) in a headless Chromium during a run
// (flexarm-run --bridge, DDS domain 170, 6 learning trials). tools/npm/page_check.mjs opens the
// URL flexarm-run prints for the page as soon as it is printed (the run waits 8 s before
// trial 0), waits until the page says the experiment is done, and reads what it drew from
// <body data-...>. The page must have drawn every trial's max|e_k|, equal to what the
// supervisor computed from the same records (summary.json) to 1e-12 relative: it decoded the
// CDR of the PlantTrial and EstimateTrial samples and rebuilt the reference itself. The
// screenshot stays in the test's output folder (printed).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "e2e_support.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

constexpr int kDomain = 170;
constexpr int kIterations = 5;
constexpr const char* kPageLine = "flexarm-run: live page ";

TEST(PageE2E, ChromiumShowsEveryTrialsErrorDuringTheRun) {
  if (!fs::exists("/usr/bin/chromium")) GTEST_SKIP() << "no /usr/bin/chromium (Debian chromium)";
  const std::string script = std::string(FLEXARM_NPM_DIR) + "/page_check.mjs";
  ASSERT_TRUE(fs::exists(std::string(FLEXARM_NPM_DIR) + "/node_modules/ws"))
      << "tools/lab deps installs the npm packages into " << FLEXARM_NPM_DIR;
  const fs::path out = fs::path(::testing::TempDir()) / "flexarm_e2e_page";
  const fs::path screenshot = out / "page.png";

  std::thread browser;
  flexarm::e2e::CommandResult page;
  const flexarm::e2e::RunResult r = flexarm::e2e::runFlexarm(
      "e2e_page", kDomain,
      "--iterations " + std::to_string(kIterations) + " --skip-identify --bridge --bridge-port " +
          std::to_string(18000 + kDomain) + " --start-delay 8",
      240, [&](const std::string& line) {
        if (line.rfind(kPageLine, 0) != 0 || browser.joinable()) return;
        const std::string url = line.substr(std::string(kPageLine).size());
        browser = std::thread([&page, url, script, screenshot] {
          page = flexarm::e2e::runCommand(
              "node '" + script + "' --url '" + url +
              "' --until 'document.body.dataset.phase === \"done\"' --timeout 120 --screenshot '" +
              screenshot.string() + "' 2>&1");
        });
      });
  if (browser.joinable()) browser.join();
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_EQ(page.status, 0) << page.out;
  const json report = json::parse(page.out.substr(page.out.find('{')), nullptr, false);
  ASSERT_TRUE(report.is_object()) << page.out;
  const json& ds = report.at("dataset");
  // Connected once; at the end the run has stopped the bridge.
  EXPECT_EQ(ds.value("connections", ""), "1") << page.out;
  EXPECT_EQ(ds.value("trial", ""), std::to_string(kIterations)) << "trial k of K at the end";

  // At least 3 trials in the max|e_k| plot; with the page open before trial 0, all K + 1.
  const int drawn = std::stoi(ds.value("trialsDrawn", "0"));
  EXPECT_GE(drawn, 3) << page.out;
  EXPECT_EQ(drawn, kIterations + 1) << page.out;
  const json errors = json::parse(ds.value("errors", "[]"));
  const json& trials = r.summary.at("trials");
  ASSERT_EQ(trials.size(), static_cast<std::size_t>(kIterations + 1));
  for (const json& e : errors) {
    const int k = e.at("trial");
    ASSERT_TRUE(k >= 0 && k <= kIterations) << e;
    const json& want = trials.at(static_cast<std::size_t>(k));
    for (const auto& [mine, theirs] :
         {std::pair{"encoder", "max_error_encoder"}, std::pair{"estimate", "max_error_estimate"}}) {
      const double a = e.at(mine), b = want.at(theirs);
      EXPECT_NEAR(a, b, 1e-12 * std::abs(b)) << "trial " << k << " " << mine;
    }
  }
  // The current trial's curves: every sample of the last trial drawn.
  EXPECT_EQ(ds.value("samplesDrawn", ""), "376");
  EXPECT_TRUE(report.at("console").empty() ||
              report.at("console").dump().find("exception") == std::string::npos)
      << report.at("console").dump();

  ASSERT_TRUE(fs::exists(screenshot));
  std::cout << "[ page     ] screenshot " << screenshot.string() << " ("
            << fs::file_size(screenshot) << " bytes); " << drawn << " trials drawn, "
            << ds.value("messages", "?") << " messages decoded; page done " << report.at("seconds")
            << " s after it opened\n";
}

}  // namespace
