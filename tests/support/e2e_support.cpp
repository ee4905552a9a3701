#include "e2e_support.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace flexarm::e2e {

namespace fs = std::filesystem;

CommandResult runCommand(const std::string& cmd,
                         const std::function<void(const std::string&)>& on_line) {
  CommandResult r;
  FILE* pipe = popen((cmd + " 2>&1").c_str(), "r");
  if (!pipe) return r;
  char buf[4096];
  std::string line;
  while (std::fgets(buf, sizeof buf, pipe) != nullptr) {
    r.out += buf;
    line += buf;
    if (!line.empty() && line.back() == '\n') {
      line.pop_back();
      if (on_line) on_line(line);
      line.clear();
    }
  }
  const int raw = pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

RunResult runFlexarm(const std::string& name, int domain, const std::string& extra,
                     int timeout_s, const std::function<void(const std::string&)>& on_line) {
  RunResult r;
  r.out = fs::path(::testing::TempDir()) / ("flexarm_" + name);
  fs::remove_all(r.out);
  const auto t0 = std::chrono::steady_clock::now();
  CommandResult c = runCommand(
      "timeout -k 5 " + std::to_string(timeout_s) + " " FLEXARM_BIN_DIR
      "/flexarm-run --bin-dir " FLEXARM_BIN_DIR " --root " FLEXARM_SOURCE_DIR " --domain " +
          std::to_string(domain) + " --out " + r.out.string() + " " + extra,
      on_line);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.status = c.status;
  r.output = std::move(c.out);
  std::ifstream in(r.out / "summary.json");
  if (in) r.summary = nlohmann::json::parse(in, nullptr, false);
  return r;
}

Db::Db(const fs::path& p) {
  if (sqlite3_open_v2(p.c_str(), &db_, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK)
    ADD_FAILURE() << "cannot open " << p;
}

Db::~Db() { sqlite3_close(db_); }

double Db::scalar(const std::string& sql) {
  sqlite3_stmt* st = nullptr;
  double v = std::nan("");
  if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &st, nullptr) != SQLITE_OK) {
    ADD_FAILURE() << sql << ": " << sqlite3_errmsg(db_);
    return v;
  }
  if (sqlite3_step(st) == SQLITE_ROW) v = sqlite3_column_double(st, 0);
  sqlite3_finalize(st);
  return v;
}

std::string Db::text(const std::string& sql) {
  sqlite3_stmt* st = nullptr;
  std::string v;
  if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &st, nullptr) != SQLITE_OK) {
    ADD_FAILURE() << sql << ": " << sqlite3_errmsg(db_);
    return v;
  }
  if (sqlite3_step(st) == SQLITE_ROW && sqlite3_column_text(st, 0) != nullptr)
    v = reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
  sqlite3_finalize(st);
  return v;
}

std::string usedAttempt(const std::string& alias, const std::string& schema) {
  const std::string a = alias.empty() ? "" : alias + ".";
  const std::string from = schema.empty() ? "attempt" : schema + ".attempt";
  return "(" + a + "plant_id, " + a + "trial, " + a + "attempt) IN (SELECT plant_id, trial, " +
         "attempt FROM " + from + " WHERE status = 'used')";
}

std::string readFile(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace flexarm::e2e
