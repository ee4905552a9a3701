#include "run/run_summary.hpp"

#include <sqlite3.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

namespace flexarm::run {

RunSummary readRunSummary(const std::string& db_path, unsigned plant_id) {
  RunSummary s;
  s.database = db_path;
  sqlite3* raw = nullptr;
  if (sqlite3_open_v2(db_path.c_str(), &raw, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    const std::string msg = raw ? sqlite3_errmsg(raw) : "out of memory";
    sqlite3_close(raw);
    throw std::runtime_error(db_path + ": " + msg);
  }
  std::unique_ptr<sqlite3, decltype(&sqlite3_close)> db(raw, &sqlite3_close);
  const char* sql =
      "SELECT iteration, max_error_encoder, max_error_estimate, rms_error_encoder, "
      "rms_error_estimate, ratio FROM trial WHERE plant_id = ? ORDER BY iteration";
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db.get(), sql, -1, &st, nullptr) != SQLITE_OK)
    throw std::runtime_error(db_path + ": " + sqlite3_errmsg(db.get()));
  std::unique_ptr<sqlite3_stmt, decltype(&sqlite3_finalize)> stmt(st, &sqlite3_finalize);
  sqlite3_bind_int64(st, 1, plant_id);
  auto real = [st](int col) {
    return sqlite3_column_type(st, col) == SQLITE_NULL ? std::nan("")
                                                       : sqlite3_column_double(st, col);
  };
  int rc = 0;
  while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
    TrialSummary t;
    t.iteration = sqlite3_column_int(st, 0);
    t.max_error_encoder = real(1);
    t.max_error_estimate = real(2);
    t.rms_error_encoder = real(3);
    t.rms_error_estimate = real(4);
    t.ratio = real(5);
    s.trials.push_back(t);
  }
  if (rc != SQLITE_DONE) throw std::runtime_error(db_path + ": " + sqlite3_errmsg(db.get()));
  return s;
}

std::string formatTrialTable(const RunSummary& s) {
  std::string out;
  char line[160];
  std::snprintf(line, sizeof line, "%9s  %20s  %20s  %14s  %10s\n", "iteration",
                "max|e| encoder [rad]", "max|e| estimate [rad]", "rms [rad]", "ratio");
  out += line;
  for (const TrialSummary& t : s.trials) {
    std::snprintf(line, sizeof line, "%9d  %20.4e  %20.4e  %14.4e  %9.2f%%\n", t.iteration,
                  t.max_error_encoder, t.max_error_estimate, t.rms_error_encoder,
                  100.0 * t.ratio);
    out += line;
  }
  return out;
}

nlohmann::json toJson(const RunSummary& s) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  nlohmann::json j;
  j["completed"] = s.completed;
  j["iterations"] = s.iterations;
  j["clock"] = s.clock;
  j["domain_id"] = s.domain_id;
  j["elapsed_s"] = s.elapsed_s;
  j["config"] = s.config;
  j["database"] = s.database;
  j["restarts"] = s.restarts;
  j["final_ratio"] = s.trials.empty() ? nlohmann::json() : num(s.trials.back().ratio);
  j["trials"] = nlohmann::json::array();
  for (const TrialSummary& t : s.trials) {
    j["trials"].push_back({{"iteration", t.iteration},
                           {"max_error_encoder", num(t.max_error_encoder)},
                           {"max_error_estimate", num(t.max_error_estimate)},
                           {"rms_error_encoder", num(t.rms_error_encoder)},
                           {"rms_error_estimate", num(t.rms_error_estimate)},
                           {"ratio", num(t.ratio)}});
  }
  return j;
}

}  // namespace flexarm::run
