#pragma once
// Statement: one prepared SQLite statement (RAII), the run database's only contact with the
// sqlite3 statement API. Bind by position (1-based), run or step through rows, reset.
// Every failure throws std::runtime_error naming the file, the statement and sqlite3_errmsg().
// Internal to flexarm_recorder_db.
#include <sqlite3.h>

#include <cstdint>
#include <string>
#include <string_view>

namespace flexarm::recorder_db {

[[noreturn]] void fail(const std::string& path, const std::string& what, sqlite3* db);

class Statement {
 public:
  // `path` must outlive the statement (it names the file in errors).
  Statement(sqlite3* db, const std::string& path, const char* sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& bind(int i, std::int64_t v);
  Statement& bind(int i, std::uint32_t v) { return bind(i, std::int64_t{v}); }
  Statement& bind(int i, std::int32_t v) { return bind(i, std::int64_t{v}); }
  // Stored as a signed 64-bit integer (the bit pattern of v).
  Statement& bind(int i, std::uint64_t v) { return bind(i, static_cast<std::int64_t>(v)); }
  Statement& bind(int i, double v);  // NaN is bound as NULL
  Statement& bind(int i, std::string_view v);
  Statement& bind(int i, const std::string& v) { return bind(i, std::string_view(v)); }

  // Binds every argument in order, from position 1.
  template <typename... Args>
  Statement& bindAll(const Args&... args) {
    int i = 0;
    (bind(++i, args), ...);
    return *this;
  }

  // Runs a statement that returns no row, then resets it. Returns the rows it changed
  // (sqlite3_changes: 0 for an INSERT OR IGNORE that was ignored).
  int run();

  // Advances to the next row; false at the end (the statement is then reset).
  bool next();

  std::int64_t int64(int col) const { return sqlite3_column_int64(stmt_, col); }
  std::uint32_t u32(int col) const { return static_cast<std::uint32_t>(int64(col)); }
  std::int32_t i32(int col) const { return static_cast<std::int32_t>(int64(col)); }
  std::uint64_t u64(int col) const { return static_cast<std::uint64_t>(int64(col)); }
  double real(int col) const;  // NULL reads as NaN
  std::string text(int col) const;

 private:
  void check(int rc, const char* what);

  sqlite3* db_;
  const std::string* path_;
  const char* sql_;
  sqlite3_stmt* stmt_ = nullptr;
};

}  // namespace flexarm::recorder_db
