// A one-minute trial at 1 kHz (N = 60000, deploy/config/long_trial.yaml) end to end through
// the services: flexarm-run on its own domain (151), two learning trials with the Riccati
// solver, every sample of every trial recorded, the error reduced by learning.
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace fs = std::filesystem;

namespace {

std::string runCommand(const std::string& cmd, int* status) {
  std::string out;
  FILE* pipe = popen((cmd + " 2>&1").c_str(), "r");
  if (!pipe) return out;
  char buf[4096];
  std::size_t n = 0;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) out.append(buf, n);
  const int raw = pclose(pipe);
  if (status) *status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return out;
}

double scalar(sqlite3* db, const std::string& sql) {
  sqlite3_stmt* st = nullptr;
  double v = std::nan("");
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr) != SQLITE_OK) {
    ADD_FAILURE() << sql << ": " << sqlite3_errmsg(db);
    return v;
  }
  if (sqlite3_step(st) == SQLITE_ROW) v = sqlite3_column_double(st, 0);
  sqlite3_finalize(st);
  return v;
}

TEST(LongTrialE2E, SixtySecondsAtOneKilohertzRunsThroughTheServices) {
  const fs::path out = fs::path(::testing::TempDir()) / "flexarm_e2e_long_trial";
  fs::remove_all(out);
  const std::string run = FLEXARM_BIN_DIR "/flexarm-run";
  // The identification stage, where flexarm-run has one, is not what this test is about.
  const std::string help = runCommand(run + " --help", nullptr);
  const std::string skip = help.find("--skip-identify") != std::string::npos ? " --skip-identify" : "";
  int status = -1;
  const std::string output = runCommand(
      "timeout -k 5 900 " + run + " --bin-dir " FLEXARM_BIN_DIR " --root " FLEXARM_SOURCE_DIR
      " --domain 151 --iterations 2 --timeout 850 --config " FLEXARM_SOURCE_DIR
      "/deploy/config/long_trial.yaml --out " + out.string() + skip,
      &status);
  ASSERT_EQ(status, 0) << output;
  std::ifstream in(out / "summary.json");
  const nlohmann::json summary = nlohmann::json::parse(in, nullptr, false);
  ASSERT_TRUE(summary.is_object()) << output;
  EXPECT_TRUE(summary["completed"].get<bool>());
  ASSERT_EQ(summary["trials"].size(), 3u);

  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open_v2((out / "run.db").c_str(), &db, SQLITE_OPEN_READONLY, nullptr),
            SQLITE_OK);
  for (int k = 0; k <= 2; ++k) {
    SCOPED_TRACE("trial " + std::to_string(k));
    const std::string w = " WHERE plant_id = 0 AND trial = " + std::to_string(k);
    // N + 1 = 60001 samples t = 0 .. 60000, 60000 commands, 60001 estimates.
    EXPECT_EQ(scalar(db, "SELECT COUNT(DISTINCT idx) FROM sensor" + w), 60001);
    EXPECT_EQ(scalar(db, "SELECT MAX(idx) FROM sensor" + w), 60000);
    EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM command" + w), 60000);
    EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM estimate" + w), 60001);
  }
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM ilc_input WHERE iteration = 2"), 60000);
  // Learning works on the long trial too (the design predicts 30 % and 11 % of max|e0|; the
  // 4096-count arm encoder resolves 1.5 mrad of a max|e0| of about 19 mrad).
  const double e0 = scalar(db, "SELECT max_error_encoder FROM trial WHERE iteration = 0");
  const double e1 = scalar(db, "SELECT max_error_encoder FROM trial WHERE iteration = 1");
  const double e2 = scalar(db, "SELECT max_error_encoder FROM trial WHERE iteration = 2");
  EXPECT_LT(e1, 0.6 * e0);
  EXPECT_LT(e2, 0.5 * e0);
  sqlite3_close(db);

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
