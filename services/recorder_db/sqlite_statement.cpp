#include "recorder_db/sqlite_statement.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace flexarm::recorder_db {

void fail(const std::string& path, const std::string& what, sqlite3* db) {
  throw std::runtime_error("sqlite '" + path + "': " + what + ": " +
                           (db != nullptr ? sqlite3_errmsg(db) : "out of memory"));
}

Statement::Statement(sqlite3* db, const std::string& path, const char* sql)
    : db_(db), path_(&path), sql_(sql) {
  if (sqlite3_prepare_v3(db, sql, -1, SQLITE_PREPARE_PERSISTENT, &stmt_, nullptr) != SQLITE_OK)
    fail(path, std::string("prepare \"") + sql + "\"", db);
}

Statement::~Statement() { sqlite3_finalize(stmt_); }

Statement& Statement::bind(int i, std::int64_t v) {
  check(sqlite3_bind_int64(stmt_, i, v), "bind");
  return *this;
}

Statement& Statement::bind(int i, double v) {
  // SQLite turns NaN into NULL anyway; say so explicitly.
  check(std::isnan(v) ? sqlite3_bind_null(stmt_, i) : sqlite3_bind_double(stmt_, i, v), "bind");
  return *this;
}

Statement& Statement::bind(int i, std::string_view v) {
  check(sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT),
        "bind");
  return *this;
}

int Statement::run() {
  const int rc = sqlite3_step(stmt_);
  sqlite3_reset(stmt_);
  if (rc != SQLITE_DONE) fail(*path_, std::string("step \"") + sql_ + "\"", db_);
  sqlite3_clear_bindings(stmt_);
  return sqlite3_changes(db_);
}

bool Statement::next() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
  if (rc != SQLITE_DONE) fail(*path_, std::string("step \"") + sql_ + "\"", db_);
  return false;
}

double Statement::real(int col) const {
  return sqlite3_column_type(stmt_, col) == SQLITE_NULL ? std::numeric_limits<double>::quiet_NaN()
                                                        : sqlite3_column_double(stmt_, col);
}

std::string Statement::text(int col) const {
  const unsigned char* p = sqlite3_column_text(stmt_, col);
  return p != nullptr ? std::string(reinterpret_cast<const char*>(p),
                                    static_cast<std::size_t>(sqlite3_column_bytes(stmt_, col)))
                      : std::string();
}

void Statement::check(int rc, const char* what) {
  if (rc != SQLITE_OK) fail(*path_, std::string(what) + " \"" + sql_ + "\"", db_);
}

}  // namespace flexarm::recorder_db
