#pragma once
// run.db's sensor rows of the used attempts as SensorSamples, for the end-to-end tests that
// compare what a reader of the run (run.mcap, a bridge client) got with what the recorder stored.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "e2e_support.hpp"
#include "flexarm_idl/flexarm.h"

namespace flexarm::e2e {

// Every sensor row of the used attempts of `db_path`, in (plant, trial, attempt, idx) order;
// an SQLite failure is a test failure (EXPECT) and gives what was read.
inline std::vector<ilc::SensorSample> usedSensorRows(const std::filesystem::path& db_path) {
  std::vector<ilc::SensorSample> rows;
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  const std::string sql =
      "SELECT plant_id, trial, attempt, idx, stamp_ns, theta_m, arm_acc, theta_a_encoder "
      "FROM sensor WHERE " +
      usedAttempt() + " ORDER BY plant_id, trial, attempt, idx";
  sqlite3_stmt* st = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr), SQLITE_OK) << sqlite3_errmsg(db);
  while (st != nullptr && sqlite3_step(st) == SQLITE_ROW) {
    ilc::SensorSample s;
    s.plant_id(static_cast<std::uint32_t>(sqlite3_column_int64(st, 0)));
    s.trial(static_cast<std::int32_t>(sqlite3_column_int64(st, 1)));
    s.attempt(static_cast<std::uint32_t>(sqlite3_column_int64(st, 2)));
    s.index(static_cast<std::uint32_t>(sqlite3_column_int64(st, 3)));
    s.stamp_ns(static_cast<std::uint64_t>(sqlite3_column_int64(st, 4)));
    s.theta_m(sqlite3_column_double(st, 5));
    s.arm_acc(sqlite3_column_double(st, 6));
    s.theta_a_encoder(sqlite3_column_double(st, 7));
    rows.push_back(s);
  }
  sqlite3_finalize(st);
  sqlite3_close(db);
  return rows;
}

}  // namespace flexarm::e2e
