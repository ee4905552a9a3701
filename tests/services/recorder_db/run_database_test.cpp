// RunDatabase: round trips of every table, duplicates, WAL, reopening, integrity, errors.
#include "recorder_db/run_database.hpp"

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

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

SensorRow sensor(std::uint32_t plant, std::int32_t trial, std::uint32_t idx) {
  return {plant, trial, idx, 4'000'000ULL * idx + 17, 0.25 * idx, -9.81 + idx, 1.0 / 3.0};
}

TEST_F(RunDatabaseTest, RoundTripOfEveryTable) {
  RunDatabase db(path_);
  const SensorRow s = {2, 5, 7, 18'446'744'073'709'551'000ULL >> 1, 0.1, -0.2, 1e-12};
  const CommandRow c = {2, 5, 7, 123456789, 0.5, -0.25, 0.25};
  const EstimateRow e = {2, 5, 7, 0.123456789012345678};
  const IlcInputRow u = {2, 6, 0, -1.5};
  const PlantTrialRow p = {2, 5, "aborted", 100, 200, 3, "arm angle limit", 376};
  const TrialRow t = {2,   5,   100,  200,  376,
                      0.1, 0.2, 0.03, 0.04, std::numeric_limits<double>::quiet_NaN()};
  const StatusRow st = {999, "learner", 2, 5, 10, 1, 9, "flexarm/plant_trial: u.size = 3"};
  db.insert(s);
  db.insert(c);
  db.insert(e);
  db.insert(u);
  db.insert(p);
  db.insert(t);
  db.insert(st);
  db.set_meta("config", "paper.yaml");
  db.flush();
  EXPECT_EQ(db.pending(), 0u);

  ASSERT_EQ(db.sensor_rows(2, 5).size(), 1u);
  EXPECT_EQ(db.sensor_rows(2, 5)[0], s);
  ASSERT_EQ(db.command_rows(2, 5).size(), 1u);
  EXPECT_EQ(db.command_rows(2, 5)[0], c);
  ASSERT_EQ(db.estimate_rows(2, 5).size(), 1u);
  EXPECT_EQ(db.estimate_rows(2, 5)[0].theta_a_hat, e.theta_a_hat);  // bit-exact REAL
  ASSERT_EQ(db.ilc_input_rows(2, 6).size(), 1u);
  EXPECT_EQ(db.ilc_input_rows(2, 6)[0], u);
  ASSERT_EQ(db.plant_trial_rows(2).size(), 1u);
  EXPECT_EQ(db.plant_trial_rows(2)[0], p);
  ASSERT_EQ(db.trial_rows(2).size(), 1u);
  EXPECT_EQ(db.trial_rows(2)[0], t);
  EXPECT_TRUE(std::isnan(db.trial_rows(2)[0].ratio));  // NaN stored as NULL, read as NaN
  ASSERT_EQ(db.status_rows().size(), 1u);
  EXPECT_EQ(db.status_rows()[0], st);
  EXPECT_EQ(db.meta("config"), std::optional<std::string>("paper.yaml"));
  EXPECT_EQ(db.meta("schema_version"), std::optional<std::string>("1"));
  EXPECT_FALSE(db.meta("missing").has_value());

  // Other plants and trials are separate.
  EXPECT_TRUE(db.sensor_rows(2, 4).empty());
  EXPECT_TRUE(db.sensor_rows(1, 5).empty());
  EXPECT_EQ(db.count("sensor", 2, 5), 1);
  EXPECT_EQ(db.count("ilc_input", 2, 6), 1);
  EXPECT_EQ(db.count("trial", 2, 5), 1);
}

TEST_F(RunDatabaseTest, DuplicateInsertsLeaveOneRow) {
  RunDatabase db(path_, 3);  // small batches: duplicates span commits
  for (int pass = 0; pass < 3; ++pass) {
    for (std::uint32_t i = 0; i < 10; ++i) {
      db.insert(sensor(1, 0, i));
      db.insert(CommandRow{1, 0, i, i, 0.0, 0.0, 0.0});
      db.insert(EstimateRow{1, 0, i, 0.5});
      db.insert(IlcInputRow{1, 0, i, 0.5});
    }
  }
  // The first row of a key stays: a second delivery with other values does not overwrite.
  SensorRow changed = sensor(1, 0, 4);
  changed.theta_m = 99.0;
  db.insert(changed);
  db.flush();

  EXPECT_EQ(db.count("sensor", 1, 0), 10);
  EXPECT_EQ(db.count("command", 1, 0), 10);
  EXPECT_EQ(db.count("estimate", 1, 0), 10);
  EXPECT_EQ(db.count("ilc_input", 1, 0), 10);
  EXPECT_EQ(db.sensor_rows(1, 0)[4], sensor(1, 0, 4));
}

TEST_F(RunDatabaseTest, TrialSummariesAreReplaced) {
  RunDatabase db(path_);
  TrialRow t{1, 2, 10, 20, 376, 0.5, 0.6, 0.1, 0.2, 1.0};
  db.insert(t);
  t.max_error_encoder = 0.25;
  db.insert(t);
  PlantTrialRow p{1, 2, "completed", 10, 20, 0, "", 376};
  db.insert(p);
  p.outcome = "aborted";
  p.reason = "stopped";
  db.insert(p);

  ASSERT_EQ(db.trial_rows(1).size(), 1u);
  EXPECT_EQ(db.trial_rows(1)[0].max_error_encoder, 0.25);
  ASSERT_EQ(db.plant_trial_rows(1).size(), 1u);
  EXPECT_EQ(db.plant_trial_rows(1)[0], p);
}

TEST_F(RunDatabaseTest, RowsComeBackOrderedByIndex) {
  RunDatabase db(path_);
  for (std::uint32_t i : {5u, 1u, 3u, 0u, 4u, 2u}) {
    db.insert(sensor(0, 1, i));
    db.insert(EstimateRow{0, 1, i, 0.1 * i});
  }
  const auto rows = db.sensor_rows(0, 1);
  ASSERT_EQ(rows.size(), 6u);
  for (std::uint32_t i = 0; i < 6; ++i) {
    EXPECT_EQ(rows[i], sensor(0, 1, i));
    EXPECT_EQ(db.estimate_rows(0, 1)[i].idx, i);
  }
  TrialRow t{0, 3, 0, 0, 0, 0, 0, 0, 0, 0};
  db.insert(t);
  t.iteration = 1;
  db.insert(t);
  ASSERT_EQ(db.trial_rows(0).size(), 2u);
  EXPECT_EQ(db.trial_rows(0)[0].iteration, 1);
  EXPECT_EQ(db.trial_rows(0)[1].iteration, 3);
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
    db.insert(TrialRow{3, 7, 1, 2, 376, 0.1, 0.2, 0.3, 0.4, 0.5});
    db.set_meta("run", "a");
    // No flush: the destructor commits.
  }
  RunDatabase db(path_);
  EXPECT_EQ(db.count("sensor", 3, 7), 376);
  EXPECT_EQ(db.sensor_rows(3, 7).back(), sensor(3, 7, 375));
  EXPECT_EQ(db.trial_rows(3).size(), 1u);
  EXPECT_EQ(db.meta("run"), std::optional<std::string>("a"));
  EXPECT_EQ(db.meta("schema_version"), std::optional<std::string>("1"));  // not duplicated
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
  try {
    RunDatabase db(bad);
    FAIL() << "opened " << bad;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
  }
}

TEST(RunDatabaseErrors, ZeroBatchIsRejected) {
  EXPECT_THROW(RunDatabase(::testing::TempDir() + "flexarm_zero_batch.db", 0),
               std::invalid_argument);
}

TEST_F(RunDatabaseTest, CountOfAnUnknownTableThrows) {
  RunDatabase db(path_);
  EXPECT_THROW(db.count("meta", 0, 0), std::invalid_argument);
  EXPECT_THROW(db.count("sensor; DROP TABLE sensor", 0, 0), std::invalid_argument);
}

TEST_F(RunDatabaseTest, NotADatabaseFileThrowsNamingIt) {
  {
    std::FILE* f = std::fopen(path_.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    const char junk[] = "this is not an SQLite database, just text long enough to be read";
    std::fwrite(junk, 1, sizeof(junk), f);
    std::fclose(f);
  }
  try {
    RunDatabase db(path_);
    FAIL() << "opened a text file as a database";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path_), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace flexarm::recorder_db
