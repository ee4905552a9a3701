// End-to-end: the identification alone through the DDS plant. flexarm-plant, flexarm-recorder
// and flexarm-identifier (--experiment-done) run as their own processes on a private domain
// (loopback participant profile); the test judges the estimate, what the recorder stored, and
// that flexarm-identify finds the same estimate offline in the run's database and CSV.
#include <gtest/gtest.h>

#include "e2e_support.hpp"
#include <sqlite3.h>
#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <thread>

#include "config/experiment_config.hpp"
#include "run/process_group.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kBin = FLEXARM_BIN_DIR;

std::string readText(const fs::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

struct Outcome {
  int identifier = -1;
  int plant = -1;
  int recorder = -1;
  fs::path out;
  nlohmann::json result;  // identification.json
};

// plant + recorder + identifier on `domain` with `config`, until the identifier has finished
// and its EXPERIMENT_DONE has stopped the other two (120 s at most).
Outcome runIdentification(const std::string& name, int domain, const std::string& config) {
  Outcome o;
  o.out = fs::path(::testing::TempDir()) / ("flexarm_identification_e2e_" + name);
  fs::remove_all(o.out);
  fs::create_directories(o.out);
  const std::string profile = FLEXARM_SOURCE_DIR "/deploy/profiles/flexarm.xml";
  const std::vector<std::string> env = {"FASTRTPS_DEFAULT_PROFILES_FILE=" + profile};
  auto spec = [&](const std::string& service, std::vector<std::string> extra) {
    flexarm::run::ProcessSpec s;
    s.name = service;
    s.argv = {kBin + "/flexarm-" + service, "--config", config, "--domain",
              std::to_string(domain), "--profile", profile, "--participant-profile",
              "flexarm_participant_loopback"};
    s.argv.insert(s.argv.end(), extra.begin(), extra.end());
    s.log_file = (o.out / (service + ".log")).string();
    return s;
  };
  flexarm::run::ProcessGroup group;
  group.start(spec("recorder", {"--db", (o.out / "run.db").string()}), env);
  group.start(spec("plant", {"--clock", "lockstep"}), env);
  group.start(spec("identifier", {"--model-out", (o.out / "model.yaml").string(), "--json-out",
                                  (o.out / "identification.json").string(), "--csv-out",
                                  (o.out / "identification.csv").string(), "--experiment-done"}),
              env);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (group.runningCount() > 0 && std::chrono::steady_clock::now() < deadline) {
    for (const auto& e : group.poll()) {
      if (e.name == "identifier") o.identifier = e.code;
      if (e.name == "plant") o.plant = e.code;
      if (e.name == "recorder") o.recorder = e.code;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  for (const auto& e : group.stopAll(std::chrono::milliseconds(3000)))
    ADD_FAILURE() << e.name << " had to be stopped (status " << e.code << ")";
  const std::string json = readText(o.out / "identification.json");
  if (!json.empty()) o.result = nlohmann::json::parse(json, nullptr, false);
  return o;
}

// flexarm-identify with `args`; its stdout and exit status.
std::pair<int, std::string> identifyTool(const std::string& args) {
  flexarm::e2e::CommandResult r = flexarm::e2e::runCommand(kBin + "/flexarm-identify " + args);
  return {r.status, std::move(r.out)};
}

double scalar(const fs::path& db_path, const std::string& sql) {
  sqlite3* db = nullptr;
  double v = std::nan("");
  if (sqlite3_open_v2(db_path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr) == SQLITE_OK &&
        sqlite3_step(st) == SQLITE_ROW)
      v = sqlite3_column_double(st, 0);
    else
      ADD_FAILURE() << sql << ": " << sqlite3_errmsg(db);
    sqlite3_finalize(st);
  }
  sqlite3_close(db);
  return v;
}

void expectTargets(const nlohmann::json& j, const flexarm::FlexibleJointParams& truth) {
  ASSERT_TRUE(j.is_object());
  auto rel = [&](const char* key, double t) { return std::abs(j[key].get<double>() / t - 1.0); };
  EXPECT_LT(rel("Ja", truth.Ja), 0.05) << j["Ja"];
  EXPECT_LT(rel("k", truth.k), 0.05) << j["k"];
  EXPECT_LT(rel("f", truth.f), 0.05) << j["f"];
  EXPECT_LT(rel("ktau", truth.ktau), 0.05) << j["ktau"];
  EXPECT_LT(rel("b", truth.b), 0.25) << j["b"];
  EXPECT_GE(j["fit_percent"].get<double>(), 90.0);
  EXPECT_TRUE(j["minimiser"]["converged"].get<bool>());
}

std::string configWith(const std::string& name, const std::string& from, const std::string& to) {
  const std::string text = readText(FLEXARM_SOURCE_DIR "/deploy/config/paper.yaml");
  const std::string edited = std::regex_replace(text, std::regex(from), to);
  EXPECT_NE(edited, text) << from;
  const fs::path p = fs::path(::testing::TempDir()) / (name + ".yaml");
  std::ofstream(p) << edited;
  return p.string();
}

// The default experiment (open loop, PRBS +-3 V, change probability 0.1, 100 s).
TEST(IdentificationE2E, OpenLoopThroughTheDdsPlant) {
  const std::string config = FLEXARM_SOURCE_DIR "/deploy/config/paper.yaml";
  const Outcome o = runIdentification("open", 145, config);
  ASSERT_EQ(o.identifier, 0) << readText(o.out / "identifier.log");
  EXPECT_EQ(o.plant, 0) << readText(o.out / "plant.log");
  EXPECT_EQ(o.recorder, 0) << readText(o.out / "recorder.log");
  const flexarm::ExperimentConfig cfg = flexarm::loadExperimentConfig(config);
  expectTargets(o.result, cfg.simulator.plant);
  EXPECT_EQ(o.result["experiment"]["mode"], "open_loop");
  EXPECT_EQ(o.result["samples"]["estimation"].get<int>() +
                o.result["samples"]["validation"].get<int>(),
            6250);

  // The recorder stored the trial: 6251 samples, 6250 commands (u = u_ilc = the PRBS in open
  // loop), the applied input, a completed plant_trial row and no trial row.
  const fs::path db = o.out / "run.db";
  const std::string w = " WHERE plant_id = 0 AND trial = -1 AND " + flexarm::e2e::usedAttempt();
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM sensor" + w), 6251);
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM command" + w), 6250);
  EXPECT_EQ(scalar(db, "SELECT MAX(ABS(u - u_ilc)) FROM command" + w), 0.0);
  EXPECT_EQ(scalar(db, "SELECT MAX(ABS(u_ilc)) FROM command" + w), 3.0);
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM applied_input" + w), 6250);
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM plant_trial" + w + " AND outcome = 'completed'"), 1);
  EXPECT_EQ(scalar(db, "SELECT COUNT(*) FROM trial"), 0);

  // Offline, from the database and from the CSV: the same record, the same estimate.
  for (const std::string& source : {"--db " + db.string(),
                                   "--data " + (o.out / "identification.csv").string()}) {
    SCOPED_TRACE(source);
    const auto [status, text] = identifyTool(source + " --json");
    ASSERT_EQ(status, 0) << text;
    const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
    ASSERT_TRUE(j.is_object()) << text;
    for (const char* key : {"Ja", "k", "b", "f", "ktau", "fit_percent"})
      EXPECT_EQ(j[key].get<double>(), o.result[key].get<double>()) << key;
  }

  // model.yaml is a drop-in for the config's model section.
  const std::string section = readText(o.out / "model.yaml");
  const std::string yaml = std::regex_replace(
      readText(config), std::regex("model: +\\{[^}]*\\}"), section,
      std::regex_constants::format_first_only);
  const flexarm::ExperimentConfig with_estimate = flexarm::parseExperimentConfig(yaml);
  EXPECT_EQ(with_estimate.model.k, o.result["k"].get<double>());
  EXPECT_EQ(with_estimate.model.ktau, o.result["ktau"].get<double>());
}

// Around the weak stabilising loop u = u_prbs - kp theta_m (kp = 1 V/rad): the same targets,
// and the recorded commands are the excitation (u_ilc) plus -kp theta_m (u_fb).
TEST(IdentificationE2E, ClosedLoopThroughTheDdsPlant) {
  const std::string config = configWith("closed_loop_identification", "mode: open_loop",
                                        "mode: closed_loop");
  const Outcome o = runIdentification("closed", 147, config);
  ASSERT_EQ(o.identifier, 0) << readText(o.out / "identifier.log");
  const flexarm::ExperimentConfig cfg = flexarm::loadExperimentConfig(config);
  expectTargets(o.result, cfg.simulator.plant);
  EXPECT_EQ(o.result["experiment"]["mode"], "closed_loop");
  const fs::path db = o.out / "run.db";
  EXPECT_LT(scalar(db,
                   "SELECT MAX(ABS(c.u_fb + s.theta_m)) FROM command c JOIN sensor s "
                   "ON c.plant_id = s.plant_id AND c.trial = s.trial AND "
                   "c.attempt = s.attempt AND c.idx = s.idx WHERE c.trial = -1 AND " +
                       flexarm::e2e::usedAttempt("c")),
            1e-12);
  EXPECT_LT(scalar(db, "SELECT MAX(ABS(u - u_ilc - u_fb)) FROM command WHERE trial = -1"), 1e-12);
}

}  // namespace
