// A one-minute trial at 1 kHz (N = 60000, deploy/config/long_trial.yaml) end to end through
// the services: flexarm-run on its own domain (151), two learning trials with the Riccati
// solver, every sample of every trial recorded, the error reduced by learning.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "e2e_support.hpp"

namespace fs = std::filesystem;

namespace {

using flexarm::e2e::Db;

TEST(LongTrialE2E, SixtySecondsAtOneKilohertzRunsThroughTheServices) {
  const flexarm::e2e::RunResult r = flexarm::e2e::runFlexarm(
      "e2e_long_trial", 151,
      "--skip-identify --iterations 2 --timeout 850 --config " FLEXARM_SOURCE_DIR
      "/deploy/config/long_trial.yaml",
      900);
  const std::string& output = r.output;
  const fs::path& out = r.out;
  const nlohmann::json& summary = r.summary;
  ASSERT_EQ(r.status, 0) << output;
  ASSERT_TRUE(summary.is_object()) << output;
  EXPECT_TRUE(summary["completed"].get<bool>());
  ASSERT_EQ(summary["trials"].size(), 3u);

  Db db(out / "run.db");
  for (int k = 0; k <= 2; ++k) {
    SCOPED_TRACE("trial " + std::to_string(k));
    const std::string w = " WHERE plant_id = 0 AND trial = " + std::to_string(k) + " AND " +
                          flexarm::e2e::usedAttempt();
    // N + 1 = 60001 samples t = 0 .. 60000, 60000 commands, 60001 estimates.
    EXPECT_EQ(db.scalar("SELECT COUNT(DISTINCT idx) FROM sensor" + w), 60001);
    EXPECT_EQ(db.scalar("SELECT MAX(idx) FROM sensor" + w), 60000);
    EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM command" + w), 60000);
    EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM estimate" + w), 60001);
  }
  EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM ilc_input WHERE iteration = 2"), 60000);
  // Learning works on the long trial too (the design predicts 30 % and 11 % of max|e0|; the
  // 4096-count arm encoder resolves 1.5 mrad of a max|e0| of about 19 mrad).
  const double e0 = db.scalar("SELECT max_error_encoder FROM trial WHERE iteration = 0");
  const double e1 = db.scalar("SELECT max_error_encoder FROM trial WHERE iteration = 1");
  const double e2 = db.scalar("SELECT max_error_encoder FROM trial WHERE iteration = 2");
  EXPECT_LT(e1, 0.6 * e0);
  EXPECT_LT(e2, 0.5 * e0);

  // The learner logged, per update, the time from the second record to publication.
  std::ifstream log_in(out / "logs" / "learner.log");
  std::stringstream log;
  log << log_in.rdbuf();
  for (int k = 1; k <= 2; ++k) {
    EXPECT_NE(log.str().find("published U(" + std::to_string(k) +
                             ") for plant 0: "),
              std::string::npos)
        << log.str();
  }
  std::printf("long trial: max|e| %.3e -> %.3e -> %.3e rad, %.0f s\n", e0, e1, e2,
              summary["elapsed_s"].get<double>());
}

}  // namespace
