// End-to-end: run.mcap read by the viewers' own code. tools/npm/mcap_dump.mjs reads the files
// with @mcap/core (indexed reader over @mcap/nodejs; the stream reader for a file without
// summary) and decodes every message with @foxglove/omgidl-parser and
// @foxglove/omgidl-serialization from the schema stored in the file; this test then finds, per
// topic and trial, the messages and values run.db stored:
//   - a normal run (domain 174): the recorder's live run.mcap;
//   - a run whose recorder is SIGKILLed after trial 1 and restarted (domain 175): run.mcap
//     (no summary, read to its last complete chunk) and run.1.mcap together;
//   - the export of an old run.db (flexarm-export-mcap, domain 176): the run's run.db turned
//     into a schema 2 file (control without purpose and iteration), exported, every row of
//     every table a message and no message more, and the same loop samples as the live file.
// The npm packages are those of tools/npm/package-lock.json, installed by tools/lab deps into
// FLEXARM_NPM_DIR. Values are compared exactly: the doubles travel as CDR, then through
// JSON's shortest round-trip form, which reads back to the same double.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include <nlohmann/json.hpp>

#include "e2e_support.hpp"
#include "flexarm_idl/names.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using flexarm::e2e::RunResult;

// ---- the npm side -------------------------------------------------------------------------

struct Dump {
  std::vector<json> files;     // one header line per file
  std::vector<json> messages;  // every message of every file, in reading order
};

Dump npmDump(const std::vector<fs::path>& files, const fs::path& out) {
  Dump d;
  const fs::path npm = FLEXARM_NPM_DIR;
  if (!fs::is_directory(npm / "node_modules" / "@mcap" / "core")) {
    ADD_FAILURE() << "the npm packages are not in " << npm
                  << " (tools/lab deps installs them: npm ci of tools/npm/package-lock.json)";
    return d;
  }
  std::string cmd = "node " + (npm / "mcap_dump.mjs").string();
  for (const fs::path& f : files) cmd += " '" + f.string() + "'";
  cmd += " > '" + out.string() + "'";
  const flexarm::e2e::CommandResult r = flexarm::e2e::runCommand(cmd);
  EXPECT_EQ(r.status, 0) << cmd << "\n" << r.out;
  std::ifstream in(out);
  for (std::string line; std::getline(in, line);) {
    json j = json::parse(line, nullptr, false);
    if (j.is_discarded()) {
      ADD_FAILURE() << "not JSON: " << line.substr(0, 200);
      continue;
    }
    (j.contains("reader") ? d.files : d.messages).push_back(std::move(j));
  }
  return d;
}

// A 64-bit integer as the dump writes it (a decimal string) or a plain number.
std::uint64_t u64(const json& v) {
  return v.is_string() ? std::stoull(v.get<std::string>()) : v.get<std::uint64_t>();
}
// A double as the dump writes it (null: NaN).
double real(const json& v) { return v.is_null() ? std::nan("") : v.get<double>(); }
bool same(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

// ---- the run.db side ----------------------------------------------------------------------

// Every row of `sql` as JSON values (integer, real, text; NULL as null).
std::vector<std::vector<json>> rows(const fs::path& db_path, const std::string& sql) {
  std::vector<std::vector<json>> out;
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr), SQLITE_OK)
      << sqlite3_errmsg(db) << "\n"
      << sql;
  while (st != nullptr && sqlite3_step(st) == SQLITE_ROW) {
    std::vector<json> row;
    for (int c = 0; c < sqlite3_column_count(st); ++c) {
      switch (sqlite3_column_type(st, c)) {
        case SQLITE_INTEGER:
          row.emplace_back(sqlite3_column_int64(st, c));
          break;
        case SQLITE_FLOAT:
          row.emplace_back(sqlite3_column_double(st, c));
          break;
        case SQLITE_NULL:
          row.emplace_back(nullptr);
          break;
        default:
          row.emplace_back(std::string(reinterpret_cast<const char*>(sqlite3_column_text(st, c))));
      }
    }
    out.push_back(std::move(row));
  }
  sqlite3_finalize(st);
  sqlite3_close(db);
  return out;
}

// ---- the comparison -----------------------------------------------------------------------

using Key = std::tuple<std::int64_t, std::int64_t, std::int64_t, std::int64_t>;

enum class Expect {
  kLive,    // the recorder's files: every loop row is a message or in its attempt's record
            // (filled rows, a killed recorder's open chunk); a message may have no row
  kExport,  // flexarm-export-mcap: every row is a message, one message per row, no more
};

struct Counts {
  std::map<std::string, std::size_t> messages;  // per topic
  std::size_t loop_rows = 0, loop_missing = 0;
  std::size_t lost =
      0;  // estimate, control, state and status rows in a killed recorder's open chunk
};

// Checks the decoded messages against run.db, topic by topic; counts what it saw.
void compare(const Dump& d, const fs::path& db, Expect expect, Counts& counts) {
  counts = Counts{};
  std::map<std::string, std::map<Key, std::vector<const json*>>> by;  // topic -> key -> messages
  for (const json& m : d.messages) {
    const std::string topic = m["topic"];
    const json& v = m["message"];
    ++counts.messages[topic];
    Key key{0, 0, 0, 0};
    if (topic == "flexarm/sensor" || topic == "flexarm/command" || topic == "flexarm/arm_estimate")
      key = {v["plant_id"], v["trial"], v["attempt"], v["index"]};
    else if (topic == "flexarm/plant_trial" || topic == "flexarm/estimate_trial" ||
             topic == "flexarm/command_trial")
      key = {v["plant_id"], v["trial"], v["attempt"], 0};
    else if (topic == "flexarm/ilc_input")
      key = {v["plant_id"], v["iteration"], 0, 0};
    else if (topic == "flexarm/trial_control")
      key = {v["plant_id"], v["trial"], v["attempt"], v["command"]};
    else if (topic == "flexarm/trial_state")
      key = {v["plant_id"], v["trial"], v["attempt"],
             v["phase"].get<std::int64_t>() * 1'000'000 + v["index"].get<std::int64_t>()};
    else if (topic == "flexarm/status")
      key = {static_cast<std::int64_t>(u64(v["stamp_ns"])), v["role"], v["plant_id"], 0};
    by[topic][key].push_back(&m);
  }
  const bool exact = expect == Expect::kExport;
  // One message per key for the export; the live files may hold a replayed duplicate, which
  // must then carry the same values.
  auto find = [&](const std::string& topic, const Key& key) -> const json* {
    const auto t = by.find(topic);
    if (t == by.end()) return nullptr;
    const auto it = t->second.find(key);
    if (it == t->second.end()) return nullptr;
    if (exact) {
      EXPECT_EQ(it->second.size(), 1u) << topic << " has a key twice";
    }
    return &(*it->second.front())["message"];
  };
  // A loop row that is no message (its live sample never reached a file: filled from the
  // record, or in the open chunk of a recorder killed with SIGKILL) must be in the trial
  // record message of its attempt, at its index, with the same values.
  auto inRecord = [&](const char* topic, const std::vector<json>& r,
                      const std::vector<std::pair<const char*, std::size_t>>& fields) {
    const json* rec = find(topic, {r[0], r[1], r[2], 0});
    if (rec == nullptr) return false;
    const std::size_t t = r[3];
    for (const auto& [name, col] : fields)
      if (t >= (*rec)[name].size() || !same(real((*rec)[name][t]), real(r[col]))) return false;
    return true;
  };

  // A recorder killed with SIGKILL loses the messages of its open chunk, which run.db may
  // hold: those, and only those, may be missing: a row of its time after the last sensor
  // sample of the file without an end (1 s allowed for the order in which they arrived on a
  // loaded machine).
  std::set<std::string> unfinished;
  for (const json& f : d.files)
    if (!f["complete"].get<bool>()) unfinished.insert(f["file"].get<std::string>());
  std::uint64_t last_kept = 0;
  bool killed = false;
  for (const json& m : d.messages)
    if (unfinished.count(m["file"].get<std::string>()) != 0 && m["topic"] == "flexarm/sensor") {
      killed = true;
      last_kept = std::max(last_kept, u64(m["message"]["stamp_ns"]));
    }
  std::size_t lost = 0;
  auto mayBeLost = [&](const json& stamp) {
    if (exact || !killed || stamp.get<std::uint64_t>() + 1'000'000'000 < last_kept) return false;
    ++lost;
    return true;
  };

  // Loop topics, every attempt's rows.
  std::size_t missing = 0, loop_rows = 0, missing_sensors = 0, missing_estimates = 0;
  for (const auto& r : rows(db,
                            "SELECT plant_id, trial, attempt, idx, stamp_ns, theta_m, "
                            "arm_acc, theta_a_encoder FROM sensor")) {
    ++loop_rows;
    const json* m = find("flexarm/sensor", {r[0], r[1], r[2], r[3]});
    if (m == nullptr) {
      ++missing;
      ++missing_sensors;
      EXPECT_TRUE(!exact && inRecord("flexarm/plant_trial", r,
                                     {{"theta_m", 5}, {"arm_acc", 6}, {"theta_a_encoder", 7}}))
          << "sensor row of trial " << r[1] << " attempt " << r[2] << " idx " << r[3]
          << " is no message and not in its PlantTrial";
      continue;
    }
    EXPECT_EQ(u64((*m)["stamp_ns"]), r[4].get<std::uint64_t>());
    EXPECT_TRUE(same(real((*m)["theta_m"]), real(r[5])));
    EXPECT_TRUE(same(real((*m)["arm_acc"]), real(r[6])));
    EXPECT_TRUE(same(real((*m)["theta_a_encoder"]), real(r[7])))
        << "sensor trial " << r[1] << " attempt " << r[2] << " idx " << r[3];
  }
  for (const auto& r : rows(db,
                            "SELECT plant_id, trial, attempt, idx, sensor_stamp_ns, u_fb, "
                            "u_ilc, u FROM command")) {
    ++loop_rows;
    const json* m = find("flexarm/command", {r[0], r[1], r[2], r[3]});
    if (m == nullptr) {
      ++missing;
      EXPECT_TRUE(!exact &&
                  inRecord("flexarm/command_trial", r, {{"u_fb", 5}, {"u_ilc", 6}, {"u", 7}}))
          << "command row of trial " << r[1] << " attempt " << r[2] << " idx " << r[3]
          << " is no message and not in its CommandTrial";
      continue;
    }
    EXPECT_EQ(u64((*m)["sensor_stamp_ns"]), r[4].get<std::uint64_t>());
    EXPECT_TRUE(same(real((*m)["u_fb"]), real(r[5])));
    EXPECT_TRUE(same(real((*m)["u_ilc"]), real(r[6])));
    EXPECT_TRUE(same(real((*m)["u"]), real(r[7])))
        << "command trial " << r[1] << " attempt " << r[2] << " idx " << r[3];
  }
  // A filled estimate row (not received live) has no copy in a record (EstimateTrial is the
  // whole-record estimate): at most meta filled_rows' estimate count of them are missing.
  int filled_estimates = 0;
  {
    const auto f = rows(db, "SELECT value FROM meta WHERE key = 'filled_rows'");
    int fs = 0, fc = 0;
    if (!f.empty() && f[0][0].is_string())
      std::sscanf(f[0][0].get<std::string>().c_str(), "sensor=%d,command=%d,estimate=%d", &fs, &fc,
                  &filled_estimates);
  }
  for (const auto& r : rows(db,
                            "SELECT e.plant_id, e.trial, e.attempt, e.idx, e.theta_a_hat, "
                            "COALESCE(s.stamp_ns, 0) FROM estimate e LEFT JOIN sensor s "
                            "USING (plant_id, trial, attempt, idx)")) {
    ++loop_rows;
    const json* m = find("flexarm/arm_estimate", {r[0], r[1], r[2], r[3]});
    if (m == nullptr) {
      ++missing;
      if (r[5].get<std::uint64_t>() != 0 && mayBeLost(r[5])) continue;
      ++missing_estimates;
      continue;
    }
    EXPECT_TRUE(same(real((*m)["theta_a_hat"]), real(r[4])))
        << "estimate trial " << r[1] << " attempt " << r[2] << " idx " << r[3];
  }
  counts.loop_rows = loop_rows;
  counts.loop_missing = missing;
  // None missing from an export; from the live files, the filled ones at most (beside those
  // lost with a killed recorder's open chunk, counted in `lost`).
  if (exact)
    EXPECT_EQ(missing_estimates, 0u);
  else
    EXPECT_LE(missing_estimates, static_cast<std::size_t>(filled_estimates))
        << "estimate rows that are no message (" << missing_sensors << " sensor rows not one)";

  // The trial records, with their sequences, against the rows they were stored in.
  for (const auto& r : rows(db,
                            "SELECT plant_id, trial, attempt, outcome, start_ns, end_ns, "
                            "missed_commands, reason, samples FROM plant_trial")) {
    const json* m = find("flexarm/plant_trial", {r[0], r[1], r[2], 0});
    ASSERT_NE(m, nullptr) << "no PlantTrial of trial " << r[1] << " attempt " << r[2];
    EXPECT_EQ(ilc::name(static_cast<ilc::TrialOutcome>((*m)["outcome"].get<int>())),
              r[3].get<std::string>());
    EXPECT_EQ(u64((*m)["start_ns"]), r[4].get<std::uint64_t>());
    EXPECT_EQ(u64((*m)["end_ns"]), r[5].get<std::uint64_t>());
    EXPECT_EQ((*m)["missed_commands"], r[6]);
    EXPECT_EQ((*m)["reason"], r[7]);
    ASSERT_EQ((*m)["theta_m"].size(), r[8].get<std::size_t>());
    const auto sensor = rows(db,
                             "SELECT idx, theta_m, arm_acc, theta_a_encoder FROM sensor "
                             "WHERE plant_id = " +
                                 r[0].dump() + " AND trial = " + r[1].dump() +
                                 " AND attempt = " + r[2].dump() + " ORDER BY idx");
    ASSERT_EQ(sensor.size(), r[8].get<std::size_t>()) << "trial " << r[1];
    for (const auto& s : sensor) {
      const std::size_t t = s[0];
      EXPECT_TRUE(same(real((*m)["theta_m"][t]), real(s[1])));
      EXPECT_TRUE(same(real((*m)["arm_acc"][t]), real(s[2])));
      EXPECT_TRUE(same(real((*m)["theta_a_encoder"][t]), real(s[3])))
          << "PlantTrial " << r[1] << " t " << t;
    }
    const auto u = rows(db, "SELECT u FROM applied_input WHERE plant_id = " + r[0].dump() +
                                " AND trial = " + r[1].dump() + " AND attempt = " + r[2].dump() +
                                " ORDER BY idx");
    ASSERT_EQ((*m)["u"].size(), u.size());
    for (std::size_t t = 0; t < u.size(); ++t) EXPECT_TRUE(same(real((*m)["u"][t]), real(u[t][0])));
  }
  for (const auto& r : rows(db,
                            "SELECT plant_id, trial, attempt, estimator, samples, "
                            "missing FROM estimate_trial")) {
    const json* m = find("flexarm/estimate_trial", {r[0], r[1], r[2], 0});
    ASSERT_NE(m, nullptr) << "no EstimateTrial of trial " << r[1] << " attempt " << r[2];
    EXPECT_EQ((*m)["estimator"], r[3]);
    const auto theta = rows(
        db, "SELECT theta_a_hat FROM trial_estimate WHERE plant_id = " + r[0].dump() +
                " AND trial = " + r[1].dump() + " AND attempt = " + r[2].dump() + " ORDER BY idx");
    ASSERT_EQ((*m)["theta_a_hat"].size(), theta.size());
    ASSERT_EQ(theta.size(), r[4].get<std::size_t>());
    for (std::size_t t = 0; t < theta.size(); ++t)
      EXPECT_TRUE(same(real((*m)["theta_a_hat"][t]), real(theta[t][0])));
  }
  for (const auto& r : rows(db, "SELECT plant_id, trial, attempt, samples FROM command_trial")) {
    const json* m = find("flexarm/command_trial", {r[0], r[1], r[2], 0});
    ASSERT_NE(m, nullptr) << "no CommandTrial of trial " << r[1] << " attempt " << r[2];
    EXPECT_EQ((*m)["u"].size(), r[3].get<std::size_t>());
  }
  std::size_t inputs = 0;
  for (const auto& r : rows(db,
                            "SELECT plant_id, iteration, COUNT(*) FROM ilc_input GROUP BY "
                            "plant_id, iteration")) {
    ++inputs;
    const json* m = find("flexarm/ilc_input", {r[0], r[1], 0, 0});
    ASSERT_NE(m, nullptr) << "no IlcInput of iteration " << r[1];
    const auto u = rows(db, "SELECT u FROM ilc_input WHERE plant_id = " + r[0].dump() +
                                " AND iteration = " + r[1].dump() + " ORDER BY idx");
    ASSERT_EQ((*m)["u"].size(), u.size());
    for (std::size_t t = 0; t < u.size(); ++t) EXPECT_TRUE(same(real((*m)["u"][t]), real(u[t][0])));
  }

  // Control, state and status messages, one row each.
  const std::map<std::string, int> command_of = {
      {ilc::name(ilc::TRIAL_START), ilc::TRIAL_START},
      {ilc::name(ilc::TRIAL_STOP), ilc::TRIAL_STOP},
      {ilc::name(ilc::TRIAL_ABORT), ilc::TRIAL_ABORT},
      {ilc::name(ilc::TRIAL_RESET), ilc::TRIAL_RESET},
      {ilc::name(ilc::EXPERIMENT_DONE), ilc::EXPERIMENT_DONE}};
  // Schema 2 has no purpose and iteration: learning trials of their own number.
  const bool schema2 =
      rows(db, "SELECT value FROM meta WHERE key = 'schema_version'").at(0).at(0) == "2";
  const auto control = rows(db, std::string("SELECT plant_id, trial, attempt, command, samples, ") +
                                    (schema2 ? "'learning', trial" : "purpose, iteration") +
                                    ", stamp_ns FROM control");
  for (const auto& r : control) {
    const json* m = find("flexarm/trial_control", {r[0], r[1], r[2], command_of.at(r[3])});
    if (m == nullptr && mayBeLost(r[7])) continue;
    ASSERT_NE(m, nullptr) << "no TrialControl " << r[3] << " of trial " << r[1];
    EXPECT_EQ((*m)["samples"], r[4]);
    EXPECT_EQ(ilc::name(static_cast<ilc::TrialPurpose>((*m)["purpose"].get<int>())),
              r[5].get<std::string>());
    EXPECT_EQ((*m)["iteration"], r[6]);
  }
  const std::map<std::string, int> phase_of = {
      {ilc::name(ilc::PHASE_IDLE), ilc::PHASE_IDLE},
      {ilc::name(ilc::PHASE_RESETTING), ilc::PHASE_RESETTING},
      {ilc::name(ilc::PHASE_READY), ilc::PHASE_READY},
      {ilc::name(ilc::PHASE_RUNNING), ilc::PHASE_RUNNING},
      {ilc::name(ilc::PHASE_COMPLETED), ilc::PHASE_COMPLETED},
      {ilc::name(ilc::PHASE_ABORTED), ilc::PHASE_ABORTED}};
  const auto states =
      rows(db, "SELECT plant_id, trial, attempt, phase, idx, stamp_ns FROM trial_state");
  for (const auto& r : states) {
    const json* m =
        find("flexarm/trial_state",
             {r[0], r[1], r[2], phase_of.at(r[3]) * 1'000'000 + r[4].get<std::int64_t>()});
    if (m == nullptr && mayBeLost(r[5])) continue;
    EXPECT_NE(m, nullptr) << "no TrialState " << r[3] << " of trial " << r[1];
  }
  const std::map<std::string, int> role_of = {
      {ilc::name(ilc::ROLE_PLANT), ilc::ROLE_PLANT},
      {ilc::name(ilc::ROLE_ESTIMATOR), ilc::ROLE_ESTIMATOR},
      {ilc::name(ilc::ROLE_CONTROLLER), ilc::ROLE_CONTROLLER},
      {ilc::name(ilc::ROLE_LEARNER), ilc::ROLE_LEARNER},
      {ilc::name(ilc::ROLE_RECORDER), ilc::ROLE_RECORDER},
      {ilc::name(ilc::ROLE_SUPERVISOR), ilc::ROLE_SUPERVISOR},
      {ilc::name(ilc::ROLE_IDENTIFIER), ilc::ROLE_IDENTIFIER}};
  const auto status = rows(db, "SELECT stamp_ns, role, plant_id, messages_in FROM status");
  for (const auto& r : status) {
    const json* m = find("flexarm/status", {r[0], role_of.at(r[1]), r[2], 0});
    if (m == nullptr && mayBeLost(r[0])) continue;
    ASSERT_NE(m, nullptr) << "no ServiceStatus " << r[1] << " at " << r[0];
    EXPECT_EQ(u64((*m)["messages_in"]), r[3].get<std::uint64_t>());
  }

  counts.lost = lost;
  if (exact) {  // and nothing more than run.db holds
    auto n = [&](const std::string& sql) { return rows(db, sql)[0][0].get<std::size_t>(); };
    EXPECT_EQ(counts.messages["flexarm/sensor"], n("SELECT COUNT(*) FROM sensor"));
    EXPECT_EQ(counts.messages["flexarm/command"], n("SELECT COUNT(*) FROM command"));
    EXPECT_EQ(counts.messages["flexarm/arm_estimate"], n("SELECT COUNT(*) FROM estimate"));
    EXPECT_EQ(counts.messages["flexarm/plant_trial"], n("SELECT COUNT(*) FROM plant_trial"));
    EXPECT_EQ(counts.messages["flexarm/estimate_trial"], n("SELECT COUNT(*) FROM estimate_trial"));
    EXPECT_EQ(counts.messages["flexarm/command_trial"], n("SELECT COUNT(*) FROM command_trial"));
    EXPECT_EQ(counts.messages["flexarm/ilc_input"], inputs);
    EXPECT_EQ(counts.messages["flexarm/trial_control"], control.size());
    EXPECT_EQ(counts.messages["flexarm/trial_state"], states.size());
    EXPECT_EQ(counts.messages["flexarm/status"], status.size());
    EXPECT_EQ(counts.messages.count("flexarm/plant_diagnostics"), 0u);
  }
}

void print(const char* what, const Dump& d, const Counts& c) {
  std::cout << "[ npm mcap ] " << what << ":";
  for (const json& f : d.files)
    std::cout << " " << fs::path(f["file"].get<std::string>()).filename().string() << " ("
              << f["reader"].get<std::string>() << ", " << f["messages"] << " messages)";
  std::cout << "; " << d.messages.size() << " decoded, " << c.loop_rows << " loop rows, "
            << c.loop_missing << " not a message (in their records), " << c.lost
            << " rows lost with a killed recorder's open chunk\n";
}

// Every file read, with the reader its end calls for, and every channel the IDL's.
void expectFiles(const Dump& d, const std::vector<std::string>& readers, const char* library) {
  ASSERT_EQ(d.files.size(), readers.size());
  for (std::size_t i = 0; i < readers.size(); ++i) {
    EXPECT_EQ(d.files[i]["reader"], readers[i]) << d.files[i].dump();
    EXPECT_EQ(d.files[i]["library"], library) << d.files[i].dump();
    EXPECT_EQ(d.files[i]["channels"], 11) << d.files[i].dump();
  }
}

TEST(McapNpmE2E, ViewersLibrariesReadTheLiveRunMcapAsRunDbStoredIt) {
  const RunResult r =
      flexarm::e2e::runFlexarm("e2e_mcap_npm", 174, "--iterations 3 --skip-identify", 240);
  ASSERT_EQ(r.status, 0) << r.output;
  const Dump d = npmDump({r.out / "run.mcap"}, r.out / "run.mcap.jsonl");
  expectFiles(d, {"indexed"}, "flexarm-recorder");
  ASSERT_EQ(d.messages.size(), d.files[0]["messages"].get<std::size_t>());
  Counts c;
  compare(d, r.out / "run.db", Expect::kLive, c);
  print("live run", d, c);
  for (const char* topic :
       {"flexarm/sensor", "flexarm/command", "flexarm/arm_estimate", "flexarm/ilc_input",
        "flexarm/plant_trial", "flexarm/estimate_trial", "flexarm/command_trial",
        "flexarm/trial_control", "flexarm/trial_state", "flexarm/status"})
    EXPECT_GT(c.messages.count(topic), 0u) << topic;
}

TEST(McapNpmE2E, KilledAndRestartedRecorderLeavesFilesTheViewersRead) {
  bool killed = false;
  int kill_status = -1;
  const RunResult r = flexarm::e2e::runFlexarm(
      "e2e_mcap_npm_restart", 175, "--iterations 3 --skip-identify", 240,
      [&](const std::string& line) {
        if (killed || line.rfind("trial 1 of ", 0) != 0) return;
        killed = true;
        kill_status =
            std::system("pkill -KILL -f '^" FLEXARM_BIN_DIR "/flexarm-recorder .*--domain 175 '");
      });
  ASSERT_TRUE(killed) << r.output;
  ASSERT_EQ(kill_status, 0) << "no recorder of domain 175 to kill\n" << r.output;
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_GE(r.summary["restarts"].get<int>(), 1) << r.output;
  ASSERT_TRUE(fs::exists(r.out / "run.1.mcap")) << r.output;
  const Dump d = npmDump({r.out / "run.mcap", r.out / "run.1.mcap"}, r.out / "run.mcap.jsonl");
  expectFiles(d, {"stream", "indexed"}, "flexarm-recorder");
  if (d.files.size() == 2) {
    EXPECT_FALSE(d.files[0]["complete"].get<bool>()) << "the killed recorder's file has no end";
    EXPECT_GT(d.files[0]["messages"].get<std::size_t>(), 0u) << "its complete chunks are read";
  }
  Counts c;
  compare(d, r.out / "run.db", Expect::kLive, c);
  print("recorder killed and restarted", d, c);
}

TEST(McapNpmE2E, ExportOfAnOldRunDbHoldsEveryRowAndTheLiveFilesSamples) {
  const RunResult r =
      flexarm::e2e::runFlexarm("e2e_mcap_npm_export", 176, "--iterations 2 --skip-identify", 240);
  ASSERT_EQ(r.status, 0) << r.output;

  // The run as one recorded before purpose and iteration existed: schema 2, no run.mcap.
  const fs::path old = r.out / "old";
  fs::create_directories(old);
  fs::copy_file(r.out / "run.db", old / "run.db", fs::copy_options::overwrite_existing);
  const std::string downgrade =
      "sqlite3 '" + (old / "run.db").string() +
      "' \"ALTER TABLE control DROP COLUMN purpose; ALTER TABLE control DROP COLUMN iteration; "
      "UPDATE meta SET value = '2' WHERE key = 'schema_version';\"";
  const auto dg = flexarm::e2e::runCommand(downgrade);
  ASSERT_EQ(dg.status, 0) << dg.out;

  const std::string exporter = FLEXARM_BIN_DIR "/flexarm-export-mcap";
  const auto ex = flexarm::e2e::runCommand(exporter + " --run '" + old.string() + "' --json");
  ASSERT_EQ(ex.status, 0) << ex.out;
  const json result = json::parse(ex.out.substr(ex.out.find('{')), nullptr, false);
  ASSERT_FALSE(result.is_discarded()) << ex.out;
  EXPECT_EQ(result["schema_version"], 2);
  // A second export never overwrites the file.
  const auto again = flexarm::e2e::runCommand(exporter + " --run '" + old.string() + "'");
  EXPECT_EQ(again.status, 2) << again.out;
  EXPECT_NE(again.out.find("exists"), std::string::npos) << again.out;

  const Dump d = npmDump({old / "run.mcap"}, old / "run.mcap.jsonl");
  expectFiles(d, {"indexed"}, "flexarm-export-mcap");
  EXPECT_EQ(d.messages.size(), result["messages"].get<std::size_t>());
  // The schema 2 file's control rows become learning trials of their own number: the live
  // run.db (schema 3) says the same of this gradient-law run.
  Counts c, c3;
  compare(d, old / "run.db", Expect::kExport, c);
  compare(d, r.out / "run.db", Expect::kExport, c3);
  print("export of a schema 2 run.db", d, c);

  // The loop samples are those of the recorder's live file (which has no filled rows more).
  const Dump live = npmDump({r.out / "run.mcap"}, r.out / "run.mcap.jsonl");
  std::map<std::tuple<std::string, json>, json> live_samples;
  for (const json& m : live.messages)
    if (m["topic"] == "flexarm/sensor" || m["topic"] == "flexarm/command")
      live_samples[{m["topic"], m["message"]}] = m["message"];
  std::size_t found = 0;
  for (const json& m : d.messages)
    if ((m["topic"] == "flexarm/sensor" || m["topic"] == "flexarm/command") &&
        live_samples.count({m["topic"], m["message"]}) != 0)
      ++found;
  EXPECT_EQ(found, live_samples.size()) << "every live loop sample is in the export, equal";
}

}  // namespace
