// End-to-end tests: flexarm-run starts every service as its own process on a private domain
// (loopback-only participant profile), and the tests judge the run by what the recorder
// stored in run.db and by summary.json.
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "config/experiment_config.hpp"
#include "config/experiment_design.hpp"
#include "e2e_support.hpp"

namespace fs = std::filesystem;

namespace {

using flexarm::e2e::Db;
using flexarm::e2e::RunResult;

// Runs flexarm-run under `timeout`, on domain `domain`, into a fresh folder.
RunResult runExperiment(const std::string& name, int domain, const std::string& extra,
                        int timeout_s = 240) {
  return flexarm::e2e::runFlexarm("e2e_" + name, domain, extra, timeout_s);
}

// paper.yaml with each (regex, replacement) of `edits` applied, as TempDir()/name.yaml.
std::string writeConfig(const std::string& name,
                        const std::vector<std::pair<std::string, std::string>>& edits) {
  std::ifstream in(FLEXARM_SOURCE_DIR "/deploy/config/paper.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const auto& [from, to] : edits) {
    const std::string edited = std::regex_replace(text, std::regex(from), to);
    EXPECT_NE(edited, text) << from;
    text = edited;
  }
  const fs::path p = fs::path(::testing::TempDir()) / (name + ".yaml");
  std::ofstream(p) << text;
  return p.string();
}

std::string writeConfig(const std::string& name, const std::string& from, const std::string& to) {
  return writeConfig(name, {{from, to}});
}

// A run of 5 learning trials with `cfg` on the ideal rig: max|e_k|, k = 0 .. 5, within 1 % of
// what the design predicts (model = plant, the ILC learning on the eq. (10) estimate).
void expectThePrediction(const RunResult& r, const flexarm::ExperimentConfig& cfg) {
  const flexarm::ExperimentDesign d = flexarm::designExperiment(cfg);
  const flexarm::IlcPrediction p = flexarm::predictNominal(d, 5, /*learn_on_estimate=*/true);
  ASSERT_EQ(r.summary["trials"].size(), 6u);
  for (int k = 0; k <= 5; ++k) {
    const double got = r.summary["trials"][k]["max_error_encoder"].get<double>();
    EXPECT_NEAR(got / p.max_error(k), 1.0, 0.01) << "iteration " << k;
  }
}

// A short experiment: every trial stored completely, errors decreasing. (On the config's
// model, --skip-identify: the identification trial would add its own rows.)
TEST(ExperimentE2E, ShortRunStoresEveryTrialCompletely) {
  const RunResult r = runExperiment("short", 141, "--iterations 3 --skip-identify");
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_TRUE(r.summary.is_object()) << r.output;
  EXPECT_TRUE(r.summary["completed"].get<bool>());
  ASSERT_EQ(r.summary["trials"].size(), 4u);
  Db db(r.out / "run.db");
  for (int k = 0; k <= 3; ++k) {
    SCOPED_TRACE("trial " + std::to_string(k));
    const std::string w = " WHERE plant_id = 0 AND trial = " + std::to_string(k) + " AND " +
                          flexarm::e2e::usedAttempt();
    // N + 1 = 376 sensor rows, indices 0..375 without gaps; 375 commands; 376 estimates.
    EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM sensor" + w), 376);
    EXPECT_EQ(db.scalar("SELECT COUNT(DISTINCT idx) FROM sensor" + w), 376);
    EXPECT_EQ(db.scalar("SELECT MAX(idx) FROM sensor" + w), 375);
    EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM command" + w), 375);
    EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM estimate" + w), 376);
  }
  // U0 = 0, then U1 .. U4: the learner updates after every trial, the last one included.
  EXPECT_EQ(db.scalar("SELECT COUNT(DISTINCT iteration) FROM ilc_input"), 5);
  EXPECT_EQ(db.scalar("SELECT MAX(ABS(u)) FROM ilc_input WHERE iteration = 0"), 0.0);
  EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM ilc_input WHERE iteration = 1"), 375);
  // Learning works: each trial's max error below the previous one.
  for (int k = 1; k <= 3; ++k) {
    EXPECT_LT(
        db.scalar("SELECT max_error_encoder FROM trial WHERE iteration = " + std::to_string(k)),
        db.scalar("SELECT max_error_encoder FROM trial WHERE iteration = " +
                  std::to_string(k - 1)));
  }
  // Every applied command stayed within the actuator limit (10 V).
  EXPECT_LE(db.scalar("SELECT MAX(ABS(u)) FROM command"), 10.0);
  // The table is printed.
  EXPECT_NE(r.output.find("iteration"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("trial 3 of 3"), std::string::npos) << r.output;

  // What the run cost. Discovery: more than nothing, less than the supervisor's 30 s
  // ready_timeout. One participant per service process (no identifier with --skip-identify).
  ASSERT_TRUE(r.summary["discovery_s"].is_number()) << r.summary.dump(2);
  EXPECT_GT(r.summary["discovery_s"].get<double>(), 0.0);
  EXPECT_LT(r.summary["discovery_s"].get<double>(), 30.0);
  EXPECT_EQ(r.summary["participants"], 6);
  std::set<std::string> names;
  for (const auto& p : r.summary["processes"]) {
    names.insert(p["name"].get<std::string>());
    EXPECT_EQ(p["runs"], 1) << p.dump();
    EXPECT_GT(p["cpu_s"].get<double>(), 0.0) << p.dump();
    // A service is a Fast DDS participant: above 5 MiB, below the 200 MiB a leak would reach.
    EXPECT_GT(p["max_rss_mb"].get<double>(), 5.0) << p.dump();
    EXPECT_LT(p["max_rss_mb"].get<double>(), 200.0) << p.dump();
  }
  EXPECT_EQ(names, (std::set<std::string>{"controller", "estimator", "learner", "plant", "recorder",
                                          "supervisor"}));
  // The recorder's lag over the live sensor samples: ordered percentiles, at most every
  // sample of the 4 trials (4 x 376) counted, most of them (a few may come from the records).
  const std::string lag = db.text("SELECT value FROM meta WHERE key = 'recorder_lag_ms'");
  double p50 = 0, p99 = 0, max = 0;
  long samples = 0;
  ASSERT_EQ(
      std::sscanf(lag.c_str(), "p50=%lf,p99=%lf,max=%lf,samples=%ld", &p50, &p99, &max, &samples),
      4)
      << lag;
  EXPECT_GT(p50, 0.0);
  EXPECT_LE(p50, p99);
  EXPECT_LE(p99, max);
  EXPECT_LE(samples, 4 * 376);
  EXPECT_GT(samples, 4 * 376 / 2);
}

// With the simulator's imperfections off, the distributed run is the lifted prediction of the
// design tool (model = plant; the ILC learns on the eq. (10) estimate): max|e_k| within 1 %.
TEST(ExperimentE2E, IdealRigMatchesTheDesignPrediction) {
  const std::string cfg_path = writeConfig("ideal", "imperfections: true", "imperfections: false");
  const RunResult r =
      runExperiment("ideal", 142, "--iterations 5 --skip-identify --config " + cfg_path);
  ASSERT_EQ(r.status, 0) << r.output;
  expectThePrediction(r, flexarm::loadExperimentConfig(cfg_path));
}

// A law other than the report's, with its defaults, run by the services on the ideal rig
// (domain `domain`, 5 learning trials): the max errors the design predicts for it (1 %, as
// above), trial 5 at most `bound` of trial 0, and the learner says which law it runs.
void expectLawOnTheIdealRig(flexarm::IlcLaw law, int domain, double bound) {
  const std::string name = flexarm::ilcLawName(law);
  const std::string cfg_path =
      writeConfig(name, {{"imperfections: true", "imperfections: false"},
                         {"iterations: 20\\}", "iterations: 20, law: " + name + "}"}});
  const flexarm::ExperimentConfig cfg = flexarm::loadExperimentConfig(cfg_path);
  ASSERT_EQ(cfg.ilc.law, law);
  const RunResult r =
      runExperiment(name, domain, "--iterations 5 --skip-identify --config " + cfg_path);
  ASSERT_EQ(r.status, 0) << r.output;
  expectThePrediction(r, cfg);
  EXPECT_LE(r.summary["trials"][5]["ratio"].get<double>(), bound);
  const std::string log = flexarm::e2e::readFile(r.out / "logs" / "learner.log");
  EXPECT_NE(log.find("law " + name), std::string::npos) << log;
}

// The heuristic law (its default gain, lead and Q filter): measured 0.67 % of trial 0 after
// 5 trials on the rig with its imperfections, 0.5 % here on the ideal one (the bound: 2 %).
TEST(ExperimentE2E, HeuristicLawOnTheIdealRigMatchesItsPrediction) {
  expectLawOnTheIdealRig(flexarm::IlcLaw::kHeuristic, 146, 0.02);
}

// The gradient law (the automatic step 1 / lambda_max): predicted 4.1 % of trial 0 after 5
// trials (the bound: 6 %).
TEST(ExperimentE2E, GradientLawOnTheIdealRigMatchesItsPrediction) {
  expectLawOnTheIdealRig(flexarm::IlcLaw::kGradient, 227, 0.06);
}

// The constrained law on the simulated rig (imperfections on, --skip-identify, 20 learning
// trials) with controller.u_max at 80 % of the 2.16 V the norm-optimal law applies there
// (1.728 V; the feedback alone needs about 2.09 V in trial 0, so trial 0 clamps whatever the
// law): the controller clamps no sample of any learning trial (k >= 1), and the final error is
// below the norm-optimal law's under the same limit (run the same way on another domain, 10
// trials: see below). The
// feed-forward may reach twice u_max (controller.ilc_max): the feedback takes it back.
TEST(ExperimentE2E, ConstrainedLawKeepsTheActuatorLimitAndBeatsNormOptimalUnderIt) {
  const std::string limit = "controller:   {u_max: 1.728, ilc_max: 3.456,";
  const std::string c_path =
      writeConfig("constrained", {{"controller:   \\{u_max: 10.0,", limit},
                                  {"iterations: 20\\}", "iterations: 20, law: constrained}"}});
  // The norm-optimal law winds up: while the controller clamps, its feed-forward grows by about
  // 0.5 V a trial (measured: 1.96 V at trial 1, 7.36 V at 10, beyond 10 V after 15, where the
  // learner refuses it) and its error stays at 34 %. It gets 10 V of room and 10 trials.
  const std::string n_path = writeConfig(
      "norm_optimal_limited",
      {{"controller:   \\{u_max: 10.0,", "controller:   {u_max: 1.728, ilc_max: 10.0,"}});
  ASSERT_EQ(flexarm::loadExperimentConfig(c_path).controller.u_max, 1.728);
  ASSERT_EQ(flexarm::loadExperimentConfig(c_path).controller.ilcLimit(), 3.456);
  const RunResult c = runExperiment("constrained", 229, "--skip-identify --config " + c_path);
  ASSERT_EQ(c.status, 0) << c.output;
  const RunResult n =
      runExperiment("norm_limited", 148, "--iterations 10 --skip-identify --config " + n_path);
  ASSERT_EQ(n.status, 0) << n.output;
  ASSERT_EQ(c.summary["trials"].size(), 21u);
  ASSERT_EQ(n.summary["trials"].size(), 11u);
  Db db(c.out / "run.db");
  const std::string used = " AND " + flexarm::e2e::usedAttempt();
  const std::string clamped =
      "SELECT COUNT(*) FROM command WHERE plant_id = 0 AND "
      "ABS(u - (u_fb + u_ilc)) > 1e-9" +
      used;
  EXPECT_GT(db.scalar(clamped + " AND trial = 0"), 0.0);  // the limit binds
  EXPECT_EQ(db.scalar(clamped + " AND trial >= 1"), 0.0);
  EXPECT_LE(db.scalar("SELECT MAX(ABS(u)) FROM command WHERE trial >= 1" + used), 1.728);
  EXPECT_LE(db.scalar("SELECT MAX(ABS(u)) FROM ilc_input"), 3.456);
  EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM command WHERE trial >= 1" + used), 20.0 * 375);
  Db ndb(n.out / "run.db");
  EXPECT_GT(ndb.scalar("SELECT COUNT(*) FROM command WHERE plant_id = 0 AND "
                       "ABS(u - (u_fb + u_ilc)) > 1e-9 AND trial >= 1" +
                       used),
            0.0);  // the norm-optimal law asks for more than the actuator gives
  EXPECT_GT(ndb.scalar("SELECT MAX(ABS(u)) FROM ilc_input WHERE iteration = 10"), 2 * 1.728);
  const double c20 = c.summary["trials"][20]["ratio"].get<double>();
  const double n20 = n.summary["trials"][10]["ratio"].get<double>();
  EXPECT_LT(c20, n20);
  EXPECT_LT(c.summary["trials"][10]["ratio"].get<double>(), n20);
  const std::string log = flexarm::e2e::readFile(c.out / "logs" / "learner.log");
  EXPECT_NE(log.find("law constrained"), std::string::npos) << log;
  RecordProperty("ratio20_constrained", std::to_string(c20));
  RecordProperty("ratio20_norm_optimal", std::to_string(n20));
  std::printf("u_max 1.728 V: ratio(20) constrained %.4f, ratio(10) norm_optimal %.4f\n", c20, n20);
}

// Beyond the report: the heuristic law as the design helper picks it for the report's model
// (tools/lab design: gain 14, lead 12, order 2, cut-off 4 Hz) on the simulated rig with its
// imperfections, 20 learning trials: max|e_20| <= 2 % of max|e_0| on the arm encoder (the
// report's design stops near 4 %). Measured: 0.67 % (docs/ilc-update.md#beyond-the-report).
TEST(ExperimentE2E, HeuristicLawByTheHelperBeatsTheReportOnTheArmEncoder) {
  const std::string cfg_path = writeConfig(
      "helper_heuristic", {{"iterations: 20\\}",
                            "iterations: 20, law: heuristic, heuristic: {gain: 14, lead: 12, "
                            "order: 2, cutoff_hz: 4}}"}});
  const RunResult r =
      runExperiment("helper_heuristic", 153, "--skip-identify --config " + cfg_path);
  ASSERT_EQ(r.status, 0) << r.output;
  const auto& t = r.summary["trials"];
  ASSERT_EQ(t.size(), 21u);
  const double e0 = t[0]["max_error_encoder"].get<double>();
  const double e20 = t[20]["max_error_encoder"].get<double>();
  EXPECT_LE(e20 / e0, 0.02);
  EXPECT_DOUBLE_EQ(t[20]["ratio"].get<double>(), e20 / e0);
  RecordProperty("ratio20_encoder", std::to_string(e20 / e0));
  std::printf("heuristic (helper's pick): ratio(5) %.4f, ratio(20) %.4f on the arm encoder\n",
              t[5]["ratio"].get<double>(), e20 / e0);
}

// The model_free law through the services, with the design model's Ja and k off by +50 %
// (the LQG and the estimate designed on it; the simulated rig keeps the paper's model): each
// learning trial is followed by the adjoint trial the learner asks for, with the input
// U_i + alpha J E_i, 20 learning iterations in 41 trials. On the wire and in run.db every
// trial carries its purpose; summary.json separates the 21 learning trials from the 20
// adjoint ones and counts both in trials_used. The law uses no model: max|e_20| <= 6 % of
// max|e_0| on the arm encoder (the bound) all the same.
TEST(ExperimentE2E, ModelFreeLawMeasuresItsGradientWithAdjointTrials) {
  const std::string cfg_path = writeConfig(
      "model_free",
      {{"model:        \\{Ja: 0.0991, k: 35.1,", "model:        {Ja: 0.14865, k: 52.65,"},
       {"simulator:\n",
        "simulator:\n  model: {Ja: 0.0991, k: 35.1, b: 0.0924, f: 0.0713, "
        "ktau: 0.122, Jm: 0.0021, r: 5}\n"},
       {"iterations: 20\\}",
        "iterations: 20, law: model_free, model_free: {step: 100, probe: 0.5}}"}});
  const RunResult r = runExperiment("model_free", 154, "--skip-identify --config " + cfg_path);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(r.summary["completed"].get<bool>());
  const auto& t = r.summary["trials"];
  ASSERT_EQ(t.size(), 21u);
  ASSERT_EQ(r.summary["adjoint_trials"].size(), 20u);
  EXPECT_EQ(r.summary["trials_used"].get<int>(), 41);
  for (int i = 0; i <= 20; ++i) {
    EXPECT_EQ(t[i]["iteration"].get<int>(), i);
    EXPECT_EQ(t[i]["trial"].get<int>(), 2 * i);
    EXPECT_EQ(t[i]["purpose"].get<std::string>(), "learning");
  }
  for (int i = 0; i < 20; ++i) {
    const auto& a = r.summary["adjoint_trials"][i];
    EXPECT_EQ(a["iteration"].get<int>(), i);
    EXPECT_EQ(a["trial"].get<int>(), 2 * i + 1);
    EXPECT_EQ(a["purpose"].get<std::string>(), "adjoint");
  }
  Db db(r.out / "run.db");
  // Every RESET and START carried the purpose and the learning iteration.
  EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM control WHERE command IN ('reset', 'start') AND "
                      "((trial % 2 = 1 AND (purpose <> 'adjoint' OR iteration <> (trial - 1) / 2))"
                      " OR (trial % 2 = 0 AND (purpose <> 'learning' OR iteration <> trial / 2)))"),
            0.0);
  EXPECT_GE(db.scalar("SELECT COUNT(DISTINCT trial) FROM control WHERE command = 'start'"), 41.0);
  // The adjoint input is U_i plus a probe of 0.5 V at most (alpha J E_i, scaled to 0.5 V).
  for (int i : {0, 7, 19}) {
    const std::string probe =
        "SELECT MAX(ABS(a.u - l.u)) FROM ilc_input a JOIN ilc_input l ON l.plant_id = a.plant_id "
        "AND l.idx = a.idx AND l.iteration = " +
        std::to_string(2 * i) + " WHERE a.iteration = " + std::to_string(2 * i + 1);
    EXPECT_NEAR(db.scalar(probe), 0.5, 1e-12) << "iteration " << i;
  }
  const double e0 = t[0]["max_error_encoder"].get<double>();
  const double e20 = t[20]["max_error_encoder"].get<double>();
  EXPECT_LE(e20 / e0, 0.06);
  const std::string log = flexarm::e2e::readFile(r.out / "logs" / "learner.log");
  EXPECT_NE(log.find("law model_free"), std::string::npos) << log;
  EXPECT_NE(log.find("adjoint trial 39 (iteration 19)"), std::string::npos) << log;
  RecordProperty("ratio20_encoder", std::to_string(e20 / e0));
  std::printf(
      "model_free, design Ja and k +50 %%: ratio(5) %.4f, ratio(20) %.4f on the arm "
      "encoder, 41 trials\n",
      t[5]["ratio"].get<double>(), e20 / e0);
}

// The report's result on the simulated rig, designed on the config's model (the true plant;
// --skip-identify): 21 trials, max|e5| <= 5 % and max|e20| <= 4 % of max|e0| on the arm
// encoder, no divergence. (Its wall time is reported in summary.json as elapsed_s, not
// asserted: timing belongs to benchmarks.)
TEST(ExperimentE2E, FullRunReachesTheReportsResult) {
  const RunResult r = runExperiment("full", 143, "--skip-identify");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto& t = r.summary["trials"];
  ASSERT_EQ(t.size(), 21u);
  EXPECT_LE(t[5]["ratio"].get<double>(), 0.05);
  EXPECT_LE(t[20]["ratio"].get<double>(), 0.04);
  for (int k = 6; k <= 20; ++k) EXPECT_LE(t[k]["ratio"].get<double>(), 0.06) << "iteration " << k;
  RecordProperty("elapsed_s", std::to_string(r.seconds));
  std::printf("full run: %.1f s, ratio(5) = %.4f, ratio(20) = %.4f\n", r.seconds,
              t[5]["ratio"].get<double>(), t[20]["ratio"].get<double>());
}

// The whole pipeline with every default: the identification trial on the DDS plant, the
// estimate from 50 % off, the LQG and the ILC designed on it, the learning trials. The
// issue's targets: Ja, k, f, ktau within 5 % of the simulator's true plant, b within 25 %,
// validation fit >= 90 %, and still max|e5| <= 5 %, max|e20| <= 4 % of max|e0|.
TEST(ExperimentE2E, IdentifyThenDesignThenLearn) {
  const RunResult r = runExperiment("pipeline", 144, "");
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_TRUE(r.summary["completed"].get<bool>()) << r.output;
  const nlohmann::json& id = r.summary["identification"];
  ASSERT_TRUE(id.is_object()) << r.summary.dump(2);
  const flexarm::ExperimentConfig cfg =
      flexarm::loadExperimentConfig(FLEXARM_SOURCE_DIR "/deploy/config/paper.yaml");
  const flexarm::FlexibleJointParams& truth = cfg.simulator.plant;
  auto rel = [&](const char* key, double t) { return std::abs(id[key].get<double>() / t - 1.0); };
  EXPECT_LT(rel("Ja", truth.Ja), 0.05) << id["Ja"];
  EXPECT_LT(rel("k", truth.k), 0.05) << id["k"];
  EXPECT_LT(rel("f", truth.f), 0.05) << id["f"];
  EXPECT_LT(rel("ktau", truth.ktau), 0.05) << id["ktau"];
  EXPECT_LT(rel("b", truth.b), 0.25) << id["b"];
  EXPECT_GE(id["fit_percent"].get<double>(), 90.0);
  EXPECT_DOUBLE_EQ(id["initial"]["Ja"].get<double>(), 1.5 * truth.Ja);
  for (const char* key : {"Ja", "k", "b", "f", "ktau"})
    EXPECT_TRUE(id["std"][key].is_number()) << key;
  // The estimate is printed beside the true values.
  EXPECT_NE(r.output.find("true"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("validation fit"), std::string::npos) << r.output;
  // The learning services designed on the estimate; the simulator kept the true plant.
  const flexarm::ExperimentConfig used =
      flexarm::loadExperimentConfig((r.out / "config_identified.yaml").string());
  EXPECT_EQ(used.model.k, id["k"].get<double>());
  EXPECT_EQ(used.simulator.plant.k, truth.k);
  EXPECT_TRUE(fs::exists(r.out / "identified_model.yaml"));
  EXPECT_TRUE(fs::exists(r.out / "identification.json"));
  // The learning targets.
  const auto& t = r.summary["trials"];
  ASSERT_EQ(t.size(), 21u);
  EXPECT_LE(t[5]["ratio"].get<double>(), 0.05);
  EXPECT_LE(t[20]["ratio"].get<double>(), 0.04);
  // The identification trial is in the database like any trial (6250 samples), without a
  // trial row; the learning trials are complete.
  Db db(r.out / "run.db");
  const std::string w = " WHERE plant_id = 0 AND trial = -1 AND " + flexarm::e2e::usedAttempt();
  EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM sensor" + w), 6251);
  EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM command" + w), 6250);
  EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM applied_input" + w), 6250);
  EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM trial WHERE iteration < 0"), 0);
  EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM sensor WHERE plant_id = 0 AND trial = 20 AND " +
                      flexarm::e2e::usedAttempt()),
            376);
  std::printf(
      "pipeline: %.1f s, Ja %+.2f %%, k %+.2f %%, b %+.2f %%, f %+.2f %%, ktau %+.2f %%, "
      "fit %.2f %%, ratio(5) = %.4f, ratio(20) = %.4f\n",
      r.seconds, 100 * (id["Ja"].get<double>() / truth.Ja - 1),
      100 * (id["k"].get<double>() / truth.k - 1), 100 * (id["b"].get<double>() / truth.b - 1),
      100 * (id["f"].get<double>() / truth.f - 1),
      100 * (id["ktau"].get<double>() / truth.ktau - 1), id["fit_percent"].get<double>(),
      t[5]["ratio"].get<double>(), t[20]["ratio"].get<double>());
}

}  // namespace
