// A lab of several rigs in one run (flexarm-run --plants N): each rig its own simulated plant
// (simulator.spread), identification, design, estimator, controller and supervisor; one
// learner and one recorder for all. Judged by what the recorder stored for every rig and by
// summary.json's `plants`. Domains 230 to 232 and 225.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <thread>

#include "config/experiment_config.hpp"
#include "e2e_support.hpp"
#include "model/rig_spread.hpp"

namespace fs = std::filesystem;

namespace {

using flexarm::e2e::Db;
using flexarm::e2e::RunResult;

constexpr int kRigs = 4;
constexpr double kSpread = 0.1;

// The paper config with simulator.spread: 0.1.
std::string spreadConfig(const std::string& name) {
  std::ifstream in(FLEXARM_SOURCE_DIR "/deploy/config/paper.yaml");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string edited =
      std::regex_replace(text, std::regex("imperfections: true"),
                         "imperfections: true\n  spread: " + std::to_string(kSpread),
                         std::regex_constants::format_first_only);
  EXPECT_NE(edited, text);
  const fs::path p = fs::path(::testing::TempDir()) / (name + ".yaml");
  std::ofstream(p) << edited;
  return p.string();
}

// Every trial 0 .. K of `plant` stored completely (its used attempt): N + 1 = 376 sensor rows
// without gaps, 375 commands, 376 estimates; and U(0) .. U(K+1).
void expectEveryRowOf(Db& db, int plant, int K) {
  for (int k = 0; k <= K; ++k) {
    SCOPED_TRACE("plant " + std::to_string(plant) + " trial " + std::to_string(k));
    const std::string w = " WHERE plant_id = " + std::to_string(plant) +
                          " AND trial = " + std::to_string(k) + " AND " +
                          flexarm::e2e::usedAttempt();
    EXPECT_EQ(db.scalar("SELECT COUNT(DISTINCT idx) FROM sensor" + w), 376);
    EXPECT_EQ(db.scalar("SELECT MAX(idx) FROM sensor" + w), 375);
    EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM command" + w), 375);
    EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM estimate" + w), 376);
  }
  EXPECT_EQ(db.scalar("SELECT COUNT(DISTINCT iteration) FROM ilc_input WHERE plant_id = " +
                      std::to_string(plant)),
            K + 2);
}

// Four rigs that differ by up to 10 %, the paper's 20 iterations: each rig identified on its
// own (its estimate near its own true plant, not the nominal one), designed on its estimate,
// and at most 5 % of its own trial-0 error after 20 iterations on its arm encoder (the issue's
// bound; one rig alone reaches 4.3 %). Nothing lost for any rig. Bound: 240 s.
TEST(ManyRigsE2E, FourRigsThatDifferAreEachIdentifiedDesignedAndLearnt) {
  const std::string cfg = spreadConfig("many_rigs_spread");
  const RunResult r = flexarm::e2e::runFlexarm(
      "many_rigs_four", 230, "--plants " + std::to_string(kRigs) + " --config " + cfg, 240);
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_TRUE(r.summary.is_object()) << r.output;
  EXPECT_TRUE(r.summary["completed"].get<bool>());
  const int K = r.summary["iterations"].get<int>();
  ASSERT_EQ(K, 20);
  ASSERT_TRUE(r.summary["plants"].is_array()) << r.summary.dump(2);
  ASSERT_EQ(r.summary["plants"].size(), static_cast<std::size_t>(kRigs));
  // The top-level trials stay plant 0's.
  EXPECT_EQ(r.summary["trials"], r.summary["plants"][0]["trials"]);

  const flexarm::ExperimentConfig config = flexarm::loadExperimentConfig(cfg);
  Db db(r.out / "run.db");
  for (int p = 0; p < kRigs; ++p) {
    SCOPED_TRACE("plant " + std::to_string(p));
    const nlohmann::json& rig = r.summary["plants"][static_cast<std::size_t>(p)];
    EXPECT_EQ(rig["plant_id"], p);
    EXPECT_TRUE(rig["completed"].get<bool>());
    ASSERT_EQ(rig["trials"].size(), static_cast<std::size_t>(K + 1));
    // The true plant is the rig's draw (rigPlant), and the identification found it: within
    // 5 % for Ja, k, f, ktau and 25 % for b (the bounds of the single-rig identification
    // tests, tests/common/identification), closer to it than the spread.
    const flexarm::FlexibleJointParams truth =
        flexarm::rigSettings(config.simulator, static_cast<std::uint32_t>(p)).plant;
    for (const auto& [name, value] : {std::pair<const char*, double>{"Ja", truth.Ja},
                                      {"k", truth.k},
                                      {"b", truth.b},
                                      {"f", truth.f},
                                      {"ktau", truth.ktau}}) {
      EXPECT_DOUBLE_EQ(rig["true_model"][name].get<double>(), value) << name;
      const double est = rig["identified_model"][name].get<double>();
      EXPECT_LT(std::abs(est / value - 1.0), std::string(name) == "b" ? 0.25 : 0.05)
          << name << " estimate " << est << " true " << value;
    }
    // Each rig's design config holds its own estimate and its own true plant.
    const fs::path design = p == 0
                                ? r.out / "config_identified.yaml"
                                : r.out / "plants" / std::to_string(p) / "config_identified.yaml";
    const flexarm::ExperimentConfig designed = flexarm::loadExperimentConfig(design.string());
    EXPECT_DOUBLE_EQ(designed.model.k, rig["identified_model"]["k"].get<double>());
    EXPECT_DOUBLE_EQ(designed.simulator.plant.k, truth.k);
    EXPECT_EQ(designed.simulator.spread, 0.0);

    const double ratio = rig["final_ratio"].get<double>();
    EXPECT_LE(ratio, 0.05) << "max|e| after " << K << " iterations / trial 0";
    EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM trial WHERE plant_id = " + std::to_string(p)), K + 1);
    expectEveryRowOf(db, p, K);
  }
  // The rigs differ: no two drew the same stiffness.
  for (int a = 0; a < kRigs; ++a)
    for (int b = a + 1; b < kRigs; ++b)
      EXPECT_NE(r.summary["plants"][a]["true_model"]["k"],
                r.summary["plants"][b]["true_model"]["k"]);
  // The printed tables: one per rig and the overview, a line per rig.
  for (int p = 0; p < kRigs; ++p)
    EXPECT_NE(r.output.find("\nplant " + std::to_string(p) + "\n"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("max|e| first [rad]"), std::string::npos) << r.output;
}

// One rig's plant killed (SIGKILL) inside its trial 4 or a later one, whatever the machine's
// load: when its supervisor has printed "trial 3 of", the test waits for "trial k started" in
// the plant's log, 15 ms, stops the plant (SIGSTOP) and, if trial k has not completed, kills it
// (else lets it go on and tries k + 1). flexarm-run restarts it, its supervisor repeats trial
// k, and every rig still completes with every row stored; the other rigs ran each trial once.
// No identification (--skip-identify): the fault is in the learning trials. Bound: 240 s.
TEST(ManyRigsE2E, ARigsPlantKilledIsRepeatedWithoutDisturbingTheOthers) {
  constexpr int kDomain = 231;
  constexpr int kVictim = 2;
  bool killed = false;
  int pkill_status = -1;
  int landed = -1;  // the trial the kill landed in
  const auto signal = [&](const char* sig) {
    const std::string cmd = std::string("pkill -") + sig + " -f '^" + FLEXARM_BIN_DIR +
                            "/flexarm-plant .*--domain " + std::to_string(kDomain) +
                            " .*--plant-id " + std::to_string(kVictim) + "( |$)'";
    return std::system(cmd.c_str());
  };
  const std::regex progress("^\\[plant " + std::to_string(kVictim) + "\\] trial 3 of ");
  const fs::path plant_log = fs::path(::testing::TempDir()) / "flexarm_many_rigs_kill" / "logs" /
                             ("plant-" + std::to_string(kVictim) + ".log");
  const std::string of_victim = "plant " + std::to_string(kVictim) + ": trial ";
  const RunResult r = flexarm::e2e::runFlexarm(
      "many_rigs_kill", kDomain, "--plants " + std::to_string(kRigs) + " --skip-identify", 240,
      [&](const std::string& line) {
        if (killed || !std::regex_search(line, progress)) return;
        const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
        for (int k = 4; landed < 0 && k < 20 && std::chrono::steady_clock::now() < deadline; ++k) {
          const std::string started = of_victim + std::to_string(k) + " started";
          const std::string ended = of_victim + std::to_string(k) + " completed";
          while (flexarm::e2e::readFile(plant_log).find(started) == std::string::npos &&
                 std::chrono::steady_clock::now() < deadline)
            std::this_thread::sleep_for(std::chrono::milliseconds(2));
          std::this_thread::sleep_for(std::chrono::milliseconds(15));
          if (signal("STOP") != 0) break;
          // The plant logs a trial's end after publishing its record: not in the log, not over.
          if (flexarm::e2e::readFile(plant_log).find(ended) == std::string::npos) landed = k;
          else signal("CONT");
        }
        pkill_status = landed >= 0 ? signal("KILL") : -1;
        signal("CONT");
        killed = true;
      });
  ASSERT_TRUE(killed) << "the progress line of plant " << kVictim << " never came\n" << r.output;
  ASSERT_GE(landed, 4) << "no trial of plant " << kVictim << " was caught running\n" << r.output;
  ASSERT_EQ(pkill_status, 0);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(r.summary["completed"].get<bool>()) << r.output;
  EXPECT_GE(r.summary["restarts"].get<int>(), 1);
  const int K = r.summary["iterations"].get<int>();
  Db db(r.out / "run.db");
  for (int p = 0; p < kRigs; ++p) {
    SCOPED_TRACE("plant " + std::to_string(p));
    const nlohmann::json& rig = r.summary["plants"][static_cast<std::size_t>(p)];
    EXPECT_TRUE(rig["completed"].get<bool>());
    EXPECT_EQ(rig["restarts"].get<int>(), p == kVictim ? 1 : 0);
    expectEveryRowOf(db, p, K);
    const double attempts =
        db.scalar("SELECT COUNT(*) FROM attempt WHERE plant_id = " + std::to_string(p));
    if (p == kVictim) {
      EXPECT_GE(db.scalar("SELECT COUNT(*) FROM attempt WHERE plant_id = " + std::to_string(p) +
                          " AND trial = " + std::to_string(landed)),
                2)
          << "trial " << landed << ", which the plant lost, was repeated\n"
          << r.output;
      EXPECT_EQ(attempts, K + 2) << "that trial only";
    } else {
      EXPECT_EQ(attempts, K + 1) << "another rig's trials ran once each";
    }
  }
}

// A plant process of this test's own, outside the run: `flexarm-plant --plant-id ID` on the
// run's domain, in the partition a rig of that id is given (plant-ID, as flexarm-run does: a
// second rig configured like the first), in the background for at most 60 s; killed by the
// destructor.
class StrayPlant {
 public:
  StrayPlant(int domain, int plant_id) : domain_(domain) {
    log_ = (fs::path(::testing::TempDir()) / ("stray_plant_" + std::to_string(domain) + ".log"))
               .string();
    const std::string profile = FLEXARM_SOURCE_DIR "/deploy/profiles/flexarm.xml";
    const std::string cmd = "FASTRTPS_DEFAULT_PROFILES_FILE=" + profile +
                            " timeout 60 " FLEXARM_BIN_DIR
                            "/flexarm-plant --config " FLEXARM_SOURCE_DIR
                            "/deploy/config/paper.yaml --domain " +
                            std::to_string(domain) + " --profile " + profile +
                            " --participant-profile flexarm_participant_loopback --plant-id " +
                            std::to_string(plant_id) + " --partition plant-" +
                            std::to_string(plant_id) + " --clock lockstep > " + log_ + " 2>&1 &";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  }
  ~StrayPlant() {
    const std::string cmd = std::string("pkill -KILL -f '^") + FLEXARM_BIN_DIR +
                            "/flexarm-plant .*--domain " + std::to_string(domain_) + " '";
    (void)std::system(cmd.c_str());
  }
  const std::string& log() const { return log_; }

 private:
  int domain_;
  std::string log_;
};

// A run of two rigs (plants 0 and 1) joined by a stray plant with id `stray_id`: the recorder
// stops it (status 2) and flexarm-run ends the run (status 3, not completed) naming the
// recorder; returns the recorder's last error line, "" after a failed assertion.
std::string strayPlantStopsTheRun(const std::string& name, int domain, int stray_id) {
  StrayPlant stray(domain, stray_id);
  const RunResult r = flexarm::e2e::runFlexarm(name, domain, "--plants 2 --skip-identify", 60);
  EXPECT_EQ(r.status, 3) << r.output;
  if (!r.summary.is_object() || !r.summary["failure"].is_object()) {
    ADD_FAILURE() << "no failure in summary.json\n" << r.output;
    return "";
  }
  EXPECT_FALSE(r.summary["completed"].get<bool>());
  const nlohmann::json& f = r.summary["failure"];
  EXPECT_EQ(f["service"], "recorder");
  EXPECT_EQ(f["exit"], 2);
  // What was stored stays readable.
  Db db(r.out / "run.db");
  EXPECT_EQ(db.text("PRAGMA integrity_check"), "ok");
  return f["last_error"].get<std::string>();
}

// Two rigs configured with the same plant id: a second plant 1 joins a run of two rigs. The
// recorder sees two participants announce plant id 1 at once, names the id and both, and
// stops; the run ends with the recorder's error instead of storing the two rigs' samples as
// one. Bound: 60 s.
TEST(ManyRigsE2E, TwoPlantsWithOneIdStopTheRunNamingTheIdAndBoth) {
  const std::string error = strayPlantStopsTheRun("many_rigs_same_id", 232, 1);
  const std::regex both(
      "plant id 1 is announced by two participants at once: "
      "([0-9a-f]{2}(\\.[0-9a-f]{2}){11}) and ([0-9a-f]{2}(\\.[0-9a-f]{2}){11})");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(error, m, both)) << error;
  EXPECT_NE(m[1].str(), m[3].str());
}

// A plant whose id is not one of the lab's (plant 7 in a run of plants 0 and 1): refused the
// same way, naming it and the lab's ids. Bound: 60 s.
TEST(ManyRigsE2E, APlantOutsideTheLabStopsTheRunNamingIt) {
  const std::string error = strayPlantStopsTheRun("many_rigs_outside", 225, 7);
  EXPECT_NE(error.find("plant id 7"), std::string::npos) << error;
  EXPECT_NE(error.find("is not a plant of this lab (plant ids 0, 1)"), std::string::npos) << error;
}

}  // namespace
