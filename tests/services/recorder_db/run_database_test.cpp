// RunDatabase: round trips of every table, attempts kept apart, which row a key keeps (and
// that insert() says so), WAL, reopening, integrity, errors.
#include "recorder_db/run_database.hpp"

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace flexarm::recorder_db {
namespace {

class RunDatabaseTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = ::testing::TempDir() + "flexarm_run_" + info->name() + "_" +
            std::to_string(::getpid()) + ".db";
    remove_files();
  }
  void TearDown() override { remove_files(); }

  void remove_files() const {
    for (const char* suffix : {"", "-wal", "-shm"}) {
      std::remove((path_ + suffix).c_str());
    }
  }

  std::string path_;
};

// Opening `path` (`what`: what the file is) throws std::runtime_error whose message contains
// each of `parts`.
void expectOpenRefused(const std::string& path, const std::string& what,
                       const std::vector<std::string>& parts) {
  try {
    RunDatabase db(path);
    ADD_FAILURE() << "opened " << what << ": " << path;
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    for (const std::string& part : parts) {
      EXPECT_NE(message.find(part), std::string::npos) << "no '" << part << "' in: " << message;
    }
  }
}

SensorRow sensor(std::uint32_t plant, std::int32_t trial, std::uint32_t idx,
                 std::uint32_t attempt = 1) {
  return {plant, trial, attempt, idx, 4'000'000ULL * idx + 17, 0.25 * idx, -9.81 + idx, 1.0 / 3.0};
}

TEST_F(RunDatabaseTest, RoundTripOfEveryTable) {
  RunDatabase db(path_);
  const SensorRow s = {2, 5, 3, 7, 18'446'744'073'709'551'000ULL >> 1, 0.1, -0.2, 1e-12};
  const CommandRow c = {2, 5, 3, 7, 123456789, 0.5, -0.25, 0.25};
  const EstimateRow e = {2, 5, 3, 7, 0.123456789012345678};
  const IlcInputRow u = {2, 6, 0, -1.5};
  const PlantTrialRow p = {2, 5, 3, "aborted", 100, 200, 3, "arm angle limit", 376};
  const EstimateTrialRow et = {2, 5, 3, "kalman", 376, 2, "4,9"};
  const CommandTrialRow ct = {2, 5, 3, 375, 370};
  const AttemptRow at = {2, 5, 3, "aborted", "arm angle limit"};
  const TrialRow t = {2,   5,   3,   100,  200,  376,
                      0.1, 0.2, 0.03, 0.04, std::numeric_limits<double>::quiet_NaN()};
  const StatusRow st = {999, "learner", 2, 5, 10, 1, 9, "flexarm/plant_trial: u.size = 3"};
  const AppliedInputRow ai = {2, 5, 3, 7, 1.25};
  const TrialEstimateRow te = {2, 5, 3, 7, -0.5};
  const ControlRow co = {11, 2, 5, 3, "start", 375};
  const TrialStateRow ts = {12, 2, 5, 3, "running", 17};
  EXPECT_TRUE(db.insert(s));
  EXPECT_TRUE(db.insert(c));
  EXPECT_TRUE(db.insert(e));
  EXPECT_TRUE(db.insert(u));
  EXPECT_TRUE(db.insert(p));
  EXPECT_TRUE(db.insert(et));
  EXPECT_TRUE(db.insert(ct));
  EXPECT_TRUE(db.insert(at));
  EXPECT_TRUE(db.insert(t));
  EXPECT_TRUE(db.insert(st));
  EXPECT_TRUE(db.insert(ai));
  EXPECT_TRUE(db.insert(te));
  EXPECT_TRUE(db.insert(co));
  EXPECT_TRUE(db.insert(ts));
  db.set_meta("config", "paper.yaml");
  db.flush();
  EXPECT_EQ(db.pending(), 0u);

  EXPECT_EQ(db.sensor_rows(2, 5, 3), std::vector<SensorRow>{s});
  EXPECT_EQ(db.command_rows(2, 5, 3), std::vector<CommandRow>{c});
  ASSERT_EQ(db.estimate_rows(2, 5, 3).size(), 1u);
  EXPECT_EQ(db.estimate_rows(2, 5, 3)[0].theta_a_hat, e.theta_a_hat);  // bit-exact REAL
  EXPECT_EQ(db.ilc_input_rows(2, 6), std::vector<IlcInputRow>{u});
  EXPECT_EQ(db.plant_trial_rows(2), std::vector<PlantTrialRow>{p});
  EXPECT_EQ(db.estimate_trial_rows(2), std::vector<EstimateTrialRow>{et});
  EXPECT_EQ(db.command_trial_rows(2), std::vector<CommandTrialRow>{ct});
  EXPECT_EQ(db.attempt_rows(2), std::vector<AttemptRow>{at});
  EXPECT_EQ(db.trial_rows(2), std::vector<TrialRow>{t});
  EXPECT_TRUE(std::isnan(db.trial_rows(2)[0].ratio));  // NaN stored as NULL, read as NaN
  EXPECT_EQ(db.status_rows(), std::vector<StatusRow>{st});
  EXPECT_EQ(db.applied_input_rows(2, 5, 3), std::vector<AppliedInputRow>{ai});
  EXPECT_EQ(db.trial_estimate_rows(2, 5, 3), std::vector<TrialEstimateRow>{te});
  EXPECT_EQ(db.control_rows(), std::vector<ControlRow>{co});
  EXPECT_EQ(db.trial_state_rows(), std::vector<TrialStateRow>{ts});
  EXPECT_EQ(db.meta("config"), std::optional<std::string>("paper.yaml"));
  EXPECT_EQ(db.meta("schema_version"), std::optional<std::string>("3"));
  EXPECT_FALSE(db.meta("missing").has_value());

  // Other plants, trials and attempts are separate.
  EXPECT_TRUE(db.sensor_rows(2, 4, 3).empty());
  EXPECT_TRUE(db.sensor_rows(1, 5, 3).empty());
  EXPECT_TRUE(db.sensor_rows(2, 5, 2).empty());
  EXPECT_EQ(db.count("sensor", 2, 5), 1);
  EXPECT_EQ(db.count("sensor", 2, 5, 3), 1);
  EXPECT_EQ(db.count("sensor", 2, 5, 1), 0);
  EXPECT_EQ(db.count("ilc_input", 2, 6), 1);
  EXPECT_EQ(db.count("trial", 2, 5), 1);
  EXPECT_EQ(db.count("trial", 2, 5, 3), 1);
  EXPECT_EQ(db.count("command_trial", 2, 5, 3), 1);
  EXPECT_EQ(db.count("attempt", 2, 5), 1);
}

// Two attempts of one trial are rows of their own; the overloads without an attempt read the
// attempt whose status is 'used', and nothing while none is.
TEST_F(RunDatabaseTest, AttemptsOfATrialAreKeptApart) {
  RunDatabase db(path_);
  for (std::uint32_t i = 0; i < 4; ++i) {
    db.insert(sensor(0, 2, i, 1));
    SensorRow second = sensor(0, 2, i, 2);
    second.theta_m = 100.0 + i;
    EXPECT_TRUE(db.insert(second)) << "attempt 2 is not a duplicate of attempt 1";
    db.insert(AppliedInputRow{0, 2, 1, i, 1.0});
    db.insert(AppliedInputRow{0, 2, 2, i, 2.0});
  }
  EXPECT_EQ(db.count("sensor", 0, 2), 8);
  EXPECT_EQ(db.count("sensor", 0, 2, 1), 4);
  EXPECT_EQ(db.sensor_rows(0, 2, 1)[3], sensor(0, 2, 3, 1));
  EXPECT_EQ(db.sensor_rows(0, 2, 2)[3].theta_m, 103.0);
  EXPECT_FALSE(db.used_attempt(0, 2).has_value());
  EXPECT_TRUE(db.sensor_rows(0, 2).empty());

  db.insert(AttemptRow{0, 2, 1, "aborted", "command timeout"});
  db.insert(AttemptRow{0, 2, 2, "used", ""});
  EXPECT_EQ(db.used_attempt(0, 2), std::optional<std::uint32_t>(2));
  ASSERT_EQ(db.sensor_rows(0, 2).size(), 4u);
  EXPECT_EQ(db.sensor_rows(0, 2)[0].attempt, 2u);
  EXPECT_EQ(db.applied_input_rows(0, 2)[1].u, 2.0);
  EXPECT_TRUE(db.sensor_rows(1, 2).empty()) << "another plant's used attempt";
  // A status is rewritten in place: one row per attempt.
  db.insert(AttemptRow{0, 2, 2, "completed", ""});
  db.insert(AttemptRow{0, 2, 1, "used", ""});
  EXPECT_EQ(db.attempt_rows(0), (std::vector<AttemptRow>{{0, 2, 1, "used", ""},
                                                          {0, 2, 2, "completed", ""}}));
  EXPECT_EQ(db.applied_input_rows(0, 2)[1].u, 1.0);
}

TEST_F(RunDatabaseTest, DuplicateInsertsLeaveOneRowAndSaySo) {
  RunDatabase db(path_, 3);  // small batches: duplicates span commits
  for (int pass = 0; pass < 3; ++pass) {
    for (std::uint32_t i = 0; i < 10; ++i) {
      EXPECT_EQ(db.insert(sensor(1, 0, i)), pass == 0);
      EXPECT_EQ(db.insert(CommandRow{1, 0, 1, i, i + 1, 0.0, 0.0, 0.0}), pass == 0);
      EXPECT_EQ(db.insert(EstimateRow{1, 0, 1, i, 0.5}), pass == 0);
      EXPECT_EQ(db.insert(IlcInputRow{1, 0, i, 0.5}), pass == 0);
      EXPECT_EQ(db.insert(TrialEstimateRow{1, 0, 1, i, 0.5}), pass == 0);
    }
    EXPECT_EQ(db.insert(PlantTrialRow{1, 0, 1, "completed", 1, 2, 0, "", 10}), pass == 0);
    EXPECT_EQ(db.insert(EstimateTrialRow{1, 0, 1, "model", 10, 0, ""}), pass == 0);
    EXPECT_EQ(db.insert(CommandTrialRow{1, 0, 1, 9, 9}), pass == 0);
    EXPECT_EQ(db.insert(ControlRow{10u + pass, 1, 0, 1, "start", 9}), pass == 0);
    EXPECT_EQ(db.insert(TrialStateRow{20u + pass, 1, 0, 1, "ready", 0}), pass == 0);
    EXPECT_EQ(db.insert(StatusRow{99, "plant", 1, 0, 1, 0, 1, ""}), pass == 0);
  }
  // The first row of a key stays: a second delivery with other values does not overwrite.
  SensorRow changed = sensor(1, 0, 4);
  changed.theta_m = 99.0;
  EXPECT_FALSE(db.insert(changed));
  EXPECT_FALSE(db.insert(PlantTrialRow{1, 0, 1, "aborted", 1, 2, 0, "later", 10}));
  db.flush();

  EXPECT_EQ(db.count("sensor", 1, 0), 10);
  EXPECT_EQ(db.count("command", 1, 0), 10);
  EXPECT_EQ(db.count("estimate", 1, 0), 10);
  EXPECT_EQ(db.count("ilc_input", 1, 0), 10);
  EXPECT_EQ(db.count("trial_estimate", 1, 0), 10);
  EXPECT_EQ(db.sensor_rows(1, 0, 1)[4], sensor(1, 0, 4));
  EXPECT_EQ(db.plant_trial_rows(1).at(0).outcome, "completed");
  // One row per command of an attempt, with the receipt time of the first.
  EXPECT_EQ(db.control_rows(), (std::vector<ControlRow>{{10, 1, 0, 1, "start", 9}}));
  EXPECT_EQ(db.trial_state_rows(), (std::vector<TrialStateRow>{{20, 1, 0, 1, "ready", 0}}));
  EXPECT_EQ(db.status_rows().size(), 1u);
}

// A sensor row filled from the PlantTrial (stamp 0) takes the stamp of the live sample that
// comes after it, and keeps the record's values.
TEST_F(RunDatabaseTest, AFilledSensorRowTakesTheLiveStamp) {
  RunDatabase db(path_);
  SensorRow filled = sensor(0, 1, 3);
  filled.stamp_ns = 0;
  EXPECT_TRUE(db.insert(filled));
  SensorRow live = sensor(0, 1, 3);
  live.theta_m = 7.0;
  EXPECT_TRUE(db.insert(live));
  SensorRow expected = filled;
  expected.stamp_ns = live.stamp_ns;
  EXPECT_EQ(db.sensor_rows(0, 1, 1), std::vector<SensorRow>{expected});
  EXPECT_FALSE(db.insert(live)) << "the stamp is set already";
  filled.stamp_ns = 0;
  EXPECT_FALSE(db.insert(filled)) << "a filled row does not take the stamp away";
  EXPECT_EQ(db.sensor_rows(0, 1, 1), std::vector<SensorRow>{expected});
}

// The learner publishes one input per iteration (a restarted one the same again): the first
// stays, and another message claiming the iteration changes nothing.
TEST_F(RunDatabaseTest, TheFirstIlcInputOfAnIterationStays) {
  RunDatabase db(path_);
  EXPECT_TRUE(db.insert(IlcInputRow{0, 3, 5, 0.25}));
  EXPECT_FALSE(db.insert(IlcInputRow{0, 3, 5, 0.25}));
  EXPECT_FALSE(db.insert(IlcInputRow{0, 3, 5, -0.75}));
  EXPECT_EQ(db.ilc_input_rows(0, 3), (std::vector<IlcInputRow>{{0, 3, 5, 0.25}}));
}

TEST_F(RunDatabaseTest, TrialRowsAreReplaced) {
  RunDatabase db(path_);
  TrialRow t{1, 2, 1, 10, 20, 376, 0.5, 0.6, 0.1, 0.2, 1.0};
  EXPECT_TRUE(db.insert(t));
  t.attempt = 2;
  t.max_error_encoder = 0.25;
  EXPECT_TRUE(db.insert(t));
  EXPECT_EQ(db.trial_rows(1), std::vector<TrialRow>{t});
}

TEST_F(RunDatabaseTest, RowsComeBackOrderedByIndex) {
  RunDatabase db(path_);
  for (std::uint32_t i : {5u, 1u, 3u, 0u, 4u, 2u}) {
    db.insert(sensor(0, 1, i));
    db.insert(EstimateRow{0, 1, 1, i, 0.1 * i});
  }
  const auto rows = db.sensor_rows(0, 1, 1);
  ASSERT_EQ(rows.size(), 6u);
  for (std::uint32_t i = 0; i < 6; ++i) {
    EXPECT_EQ(rows[i], sensor(0, 1, i));
    EXPECT_EQ(db.estimate_rows(0, 1, 1)[i].idx, i);
  }
  TrialRow t{0, 3, 1, 0, 0, 0, 0, 0, 0, 0, 0};
  db.insert(t);
  t.iteration = 1;
  db.insert(t);
  ASSERT_EQ(db.trial_rows(0).size(), 2u);
  EXPECT_EQ(db.trial_rows(0)[0].iteration, 1);
  EXPECT_EQ(db.trial_rows(0)[1].iteration, 3);
  db.insert(AttemptRow{0, 1, 2, "incomplete", ""});
  db.insert(AttemptRow{0, 1, 1, "aborted", "x"});
  db.insert(AttemptRow{0, -1, 1, "used", ""});
  const auto attempts = db.attempt_rows(0);
  ASSERT_EQ(attempts.size(), 3u);
  EXPECT_EQ(attempts[0].trial, -1);
  EXPECT_EQ(attempts[1].attempt, 1u);
  EXPECT_EQ(attempts[2].attempt, 2u);
}

TEST_F(RunDatabaseTest, WalModeIsOn) {
  RunDatabase db(path_);
  EXPECT_EQ(db.journal_mode(), "wal");
  db.insert(sensor(0, 0, 0));
  db.flush();
  // The -wal file exists while the connection is open.
  EXPECT_EQ(::access((path_ + "-wal").c_str(), F_OK), 0);

  // A second connection (as a tool would open it) sees committed rows while we write.
  sqlite3* reader = nullptr;
  ASSERT_EQ(sqlite3_open_v2(path_.c_str(), &reader, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* stmt = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(reader, "SELECT COUNT(*) FROM sensor", -1, &stmt, nullptr),
            SQLITE_OK);
  ASSERT_EQ(sqlite3_step(stmt), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int64(stmt, 0), 1);
  sqlite3_finalize(stmt);
  sqlite3_close(reader);
}

TEST_F(RunDatabaseTest, BatchesCommitEveryMRows) {
  RunDatabase db(path_, 100);
  for (std::uint32_t i = 0; i < 250; ++i) {
    db.insert(sensor(0, 0, i));
  }
  EXPECT_EQ(db.pending(), 50u);  // two batches of 100 committed
  db.flush();
  EXPECT_EQ(db.pending(), 0u);
  db.flush();  // nothing open: no-op
  EXPECT_EQ(db.count("sensor", 0, 0), 250);
}

TEST_F(RunDatabaseTest, ReopenKeepsData) {
  {
    RunDatabase db(path_);
    for (std::uint32_t i = 0; i < 376; ++i) {
      db.insert(sensor(3, 7, i));
    }
    db.insert(TrialRow{3, 7, 1, 1, 2, 376, 0.1, 0.2, 0.3, 0.4, 0.5});
    db.set_meta("run", "a");
    // No flush: the destructor commits.
  }
  RunDatabase db(path_);
  EXPECT_EQ(db.count("sensor", 3, 7), 376);
  EXPECT_EQ(db.sensor_rows(3, 7, 1).back(), sensor(3, 7, 375));
  EXPECT_EQ(db.trial_rows(3).size(), 1u);
  EXPECT_EQ(db.meta("run"), std::optional<std::string>("a"));
  EXPECT_EQ(db.meta("schema_version"), std::optional<std::string>("3"));  // not duplicated
  EXPECT_TRUE(db.integrity_ok());
}

TEST_F(RunDatabaseTest, IntegrityCheckPassesAfterManyRows) {
  RunDatabase db(path_, 1000);
  for (std::int32_t trial = 0; trial < 4; ++trial) {
    for (std::uint32_t i = 0; i < 5000; ++i) {
      db.insert(sensor(1, trial, i));
    }
  }
  db.flush();
  EXPECT_TRUE(db.integrity_ok());
  EXPECT_EQ(db.count("sensor", 1, 3), 5000);
}

TEST_F(RunDatabaseTest, MovedDatabaseKeepsWorking) {
  RunDatabase a(path_);
  a.insert(sensor(0, 0, 0));
  RunDatabase b(std::move(a));
  b.insert(sensor(0, 0, 1));
  EXPECT_EQ(b.count("sensor", 0, 0), 2);
  EXPECT_EQ(b.path(), path_);
}

TEST(RunDatabaseErrors, BadPathThrowsNamingIt) {
  const std::string bad = "/nonexistent-flexarm-dir/sub/run.db";
  expectOpenRefused(bad, "a path in a missing directory", {bad});
}

TEST(RunDatabaseErrors, ZeroBatchIsRejected) {
  EXPECT_THROW(RunDatabase(::testing::TempDir() + "flexarm_zero_batch.db", 0),
               std::invalid_argument);
}

TEST_F(RunDatabaseTest, CountOfAnUnknownTableThrows) {
  RunDatabase db(path_);
  EXPECT_THROW(db.count("meta", 0, 0), std::invalid_argument);
  EXPECT_THROW(db.count("sensor; DROP TABLE sensor", 0, 0), std::invalid_argument);
  EXPECT_THROW(db.count("ilc_input", 0, 0, 1), std::invalid_argument);  // no attempt column
}

// A file written before rows carried the attempt (schema_version 1) is refused, naming the
// file and both versions, and left as it was.
TEST_F(RunDatabaseTest, AnOlderSchemaIsRefusedNamingTheFile) {
  {
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open(path_.c_str(), &raw), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(raw,
                           "CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT);"
                           "INSERT INTO meta VALUES ('schema_version', '1');"
                           "CREATE TABLE sensor (plant_id INTEGER, trial INTEGER, idx INTEGER);",
                           nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(raw);
  }
  expectOpenRefused(path_, "a schema_version 1 file",
                    {path_, "schema_version 1", "schema_version 3"});
}

TEST_F(RunDatabaseTest, NotADatabaseFileThrowsNamingIt) {
  {
    std::FILE* f = std::fopen(path_.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    const char junk[] = "this is not an SQLite database, just text long enough to be read";
    std::fwrite(junk, 1, sizeof(junk), f);
    std::fclose(f);
  }
  expectOpenRefused(path_, "a text file as a database", {path_});
}

}  // namespace
}  // namespace flexarm::recorder_db
