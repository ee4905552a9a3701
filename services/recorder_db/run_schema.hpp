#pragma once
// The SQL of the run database (run_database.hpp documents it): the schema and the insert
// statement of every table. Internal to flexarm_recorder_db.
#include <array>
#include <cstddef>

namespace flexarm::recorder_db {

// CREATE TABLE IF NOT EXISTS of every table, and meta schema_version (RunDatabase::kSchemaVersion).
extern const char* const kSchemaSql;

// The insert statements, one per table, in this order.
enum Insert : std::size_t {
  kSensor, kCommand, kEstimate, kIlcInput, kPlantTrial, kEstimateTrial, kCommandTrial,
  kAttempt, kTrial, kStatus, kMeta, kAppliedInput, kTrialEstimate, kControl, kTrialState,
  kInsertCount
};
extern const std::array<const char*, kInsertCount> kInsertSql;

}  // namespace flexarm::recorder_db
