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
  auto query = [&](const char* sql, const auto& row) {
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(db.get(), sql, -1, &st, nullptr) != SQLITE_OK)
      throw std::runtime_error(db_path + ": " + sqlite3_errmsg(db.get()));
    std::unique_ptr<sqlite3_stmt, decltype(&sqlite3_finalize)> stmt(st, &sqlite3_finalize);
    sqlite3_bind_int64(st, 1, plant_id);
    int rc = 0;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) row(st);
    if (rc != SQLITE_DONE) throw std::runtime_error(db_path + ": " + sqlite3_errmsg(db.get()));
  };
  auto real = [](sqlite3_stmt* st, int col) {
    return sqlite3_column_type(st, col) == SQLITE_NULL ? std::nan("")
                                                       : sqlite3_column_double(st, col);
  };
  auto text = [](sqlite3_stmt* st, int col) {
    const unsigned char* p = sqlite3_column_text(st, col);
    return p != nullptr ? std::string(reinterpret_cast<const char*>(p)) : std::string();
  };
  // The purpose and learning iteration of each trial, from the supervisor's commands as the
  // recorder stored them (a trial without one: a learning trial, iteration = trial).
  query(
      "SELECT t.iteration, t.attempt, t.max_error_encoder, t.max_error_estimate, "
      "t.rms_error_encoder, t.rms_error_estimate, t.ratio, COALESCE(c.purpose, 'learning'), "
      "COALESCE(c.iteration, t.iteration) FROM trial t LEFT JOIN (SELECT plant_id, trial, "
      "MIN(purpose) AS purpose, MIN(iteration) AS iteration FROM control WHERE command IN "
      "('reset', 'start') GROUP BY plant_id, trial) c ON c.plant_id = t.plant_id AND c.trial = "
      "t.iteration WHERE t.plant_id = ? ORDER BY t.iteration",
      [&](sqlite3_stmt* st) {
        TrialSummary t;
        t.trial = sqlite3_column_int(st, 0);
        t.adjoint = text(st, 7) == "adjoint";
        t.iteration = sqlite3_column_int(st, 8);
        t.attempt = static_cast<unsigned>(sqlite3_column_int64(st, 1));
        t.max_error_encoder = real(st, 2);
        t.max_error_estimate = real(st, 3);
        t.rms_error_encoder = real(st, 4);
        t.rms_error_estimate = real(st, 5);
        t.ratio = real(st, 6);
        (t.adjoint ? s.adjoint_trials : s.trials).push_back(t);
      });
  query(
      "SELECT plant_id, trial, attempt, status, reason FROM attempt WHERE plant_id = ? AND "
      "status <> 'used' ORDER BY trial, attempt",
      [&](sqlite3_stmt* st) {
        AttemptSummary a;
        a.plant_id = static_cast<unsigned>(sqlite3_column_int64(st, 0));
        a.trial = sqlite3_column_int(st, 1);
        a.attempt = static_cast<unsigned>(sqlite3_column_int64(st, 2));
        a.status = text(st, 3);
        a.reason = text(st, 4);
        s.attempts.push_back(a);
      });
  query("SELECT MIN(stamp_ns) FROM control WHERE plant_id = ? AND trial = 0 AND command = 'reset'",
        [&](sqlite3_stmt* st) {
          if (sqlite3_column_type(st, 0) != SQLITE_NULL)
            s.first_reset_ns = sqlite3_column_int64(st, 0);
        });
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
                  t.max_error_encoder, t.max_error_estimate, t.rms_error_encoder, 100.0 * t.ratio);
    out += line;
  }
  if (!s.adjoint_trials.empty()) {
    out += "and " + std::to_string(s.adjoint_trials.size()) +
           " adjoint trials (the model_free law's measurements of Tu^T E, one after each "
           "learning iteration: trials " +
           std::to_string(s.adjoint_trials.front().trial) + " .. " +
           std::to_string(s.adjoint_trials.back().trial) + "), " +
           std::to_string(s.trials.size() + s.adjoint_trials.size()) + " trials in all\n";
  }
  for (const AttemptSummary& a : s.attempts) {
    out += "trial " + std::to_string(a.trial) + " attempt " + std::to_string(a.attempt) + ": " +
           a.status + (a.reason.empty() ? "" : " (" + a.reason + ")") +
           ", not used (its rows stay in the database)\n";
  }
  return out;
}

namespace {

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

nlohmann::json trialsJson(const std::vector<TrialSummary>& trials) {
  nlohmann::json out = nlohmann::json::array();
  for (const TrialSummary& t : trials) {
    out.push_back({{"iteration", t.iteration},
                   {"trial", t.trial},
                   {"purpose", t.adjoint ? "adjoint" : "learning"},
                   {"attempt", t.attempt},
                   {"max_error_encoder", num(t.max_error_encoder)},
                   {"max_error_estimate", num(t.max_error_estimate)},
                   {"rms_error_encoder", num(t.rms_error_encoder)},
                   {"rms_error_estimate", num(t.rms_error_estimate)},
                   {"ratio", num(t.ratio)}});
  }
  return out;
}

nlohmann::json finalRatio(const RunSummary& s) {
  return s.trials.empty() ? nlohmann::json() : num(s.trials.back().ratio);
}

}  // namespace

nlohmann::json toJson(const RunSummary& s) {
  nlohmann::json j;
  j["completed"] = s.completed;
  j["iterations"] = s.iterations;
  j["clock"] = s.clock;
  j["domain_id"] = s.domain_id;
  j["elapsed_s"] = s.elapsed_s;
  j["config"] = s.config;
  j["database"] = s.database;
  j["restarts"] = s.restarts;
  j["final_ratio"] = finalRatio(s);
  j["trials"] = trialsJson(s.trials);
  j["adjoint_trials"] = trialsJson(s.adjoint_trials);
  j["trials_used"] = s.trials.size() + s.adjoint_trials.size();
  j["attempts"] = nlohmann::json::array();
  for (const AttemptSummary& a : s.attempts) {
    j["attempts"].push_back({{"plant_id", a.plant_id},
                             {"trial", a.trial},
                             {"attempt", a.attempt},
                             {"status", a.status},
                             {"reason", a.reason}});
  }
  return j;
}

nlohmann::json toJson(const RigSummary& r) {
  return {{"plant_id", r.plant_id},
          {"true_model", r.true_model},
          {"identified_model", r.identified_model},
          {"trials", trialsJson(r.run.trials)},
          {"final_ratio", finalRatio(r.run)},
          {"restarts", r.restarts},
          {"completed", r.run.completed}};
}

std::string formatRigTable(const std::vector<RigSummary>& rigs) {
  std::string out;
  char line[200];
  std::snprintf(line, sizeof line, "%5s  %6s  %20s  %20s  %9s  %8s  %8s\n", "plant", "trials",
                "max|e| first [rad]", "max|e| last [rad]", "ratio", "not used", "restarts");
  out += line;
  for (const RigSummary& r : rigs) {
    const std::vector<TrialSummary>& t = r.run.trials;
    const double first = t.empty() ? std::nan("") : t.front().max_error_encoder;
    const double last = t.empty() ? std::nan("") : t.back().max_error_encoder;
    const double ratio = t.empty() ? std::nan("") : t.back().ratio;
    std::snprintf(line, sizeof line, "%5u  %6zu  %20.4e  %20.4e  %8.2f%%  %8zu  %8d\n", r.plant_id,
                  t.size(), first, last, 100.0 * ratio, r.run.attempts.size(), r.restarts);
    out += line;
  }
  return out;
}

}  // namespace flexarm::run
