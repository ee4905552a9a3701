// Faults end to end: one service process is killed with SIGKILL in the middle of a lockstep
// experiment; flexarm-run restarts it (as compose's restart policy would) and the experiment
// must end exactly as an undisturbed run does: the same trial table, the same ILC inputs U(k)
// bit for bit, every sample of every trial in the database, nothing lost.
//   learner     resumes from its persisted (k, U_k) and the durable trial records
//   controller  the plant misses its command, aborts the trial; the supervisor repeats it
//   recorder    resumes its database, back-fills the trials it missed from the record history
//   plant       the supervisor sees it restarted and repeats the trial it lost
// (a kill "in the middle of a trial" is sent while the plant is held inside that trial by
// SIGSTOP, so it lands there however loaded the machine is; that trial must be the one, and
// the only one, repeated)
// and one process is stopped (SIGSTOP) for 2 s in the middle of a one-minute trial, then
// continued (SIGCONT):
//   recorder    the writers' history moves on without it; the trial records (plant, estimate,
//               command) fill every row it did not get live
// and the learner and the recorder are killed together (the learner's host going down).
// The plant and the controller are killed together (the loop's host going down), and the
// plant with the recorder (a repeat while the recorder is away: attempts kept apart).
// Domains 201-206, 208, 209 (with the fault) and 211-216, 218, 219 (the undisturbed run of
// each case), 167 and 177 for the model_free law's learner. Under the
// realtime clock (domain 207) the controller is killed and the plant applies 0 V within two
// samples. Each case
// is written to the faults report (FLEXARM_FAULTS_REPORT, JSON): what was killed and when,
// what was lost, the final ratio.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "e2e_support.hpp"

namespace fs = std::filesystem;
using flexarm::e2e::Db;
using flexarm::e2e::RunResult;
using flexarm::e2e::runFlexarm;

namespace {

constexpr int kIterations = 20;  // the paper experiment: U(20) must be the undisturbed one
constexpr int kN = 375;

struct Fault {
  std::string service;
  int after_trial = 0;  ///< act once the supervisor reports this trial (-1: once all are up)
  int delay_ms = 0;     ///< and this much later (into the next trial)
  int domain = 0;
  int stop_ms = 0;      ///< 0: SIGKILL (flexarm-run restarts it); > 0: SIGSTOP, SIGCONT after
  std::string config;   ///< empty: the paper experiment
  int iterations = kIterations;
  int samples = kN;
  /// the config's law runs an adjoint trial after each learning trial (model_free): trials
  /// 0 .. 2K
  bool adjoint_trials = false;
  int lastTrial() const { return adjoint_trials ? 2 * iterations : iterations; }
  /// true: the fault lands inside trial after_trial + 1 (or the first trial after it whose
  /// plant could be stopped before its end), which must then be repeated, its attempts kept
  /// apart (stopPlantInTrial)
  bool mid_trial = false;
};

// A SIGKILL case of the paper experiment.
Fault killed(std::string service, int after_trial, int delay_ms, int domain) {
  Fault f;
  f.service = std::move(service);
  f.after_trial = after_trial;
  f.delay_ms = delay_ms;
  f.domain = domain;
  return f;
}

// A SIGKILL case inside trial `trial` (delay_ms after the plant logged its start).
Fault killedInTrial(std::string service, int trial, int delay_ms, int domain) {
  Fault f = killed(std::move(service), trial - 1, delay_ms, domain);
  f.mid_trial = true;
  return f;
}

std::string args(const Fault& f) {
  std::string a = "--skip-identify --iterations " + std::to_string(f.iterations);
  if (!f.config.empty()) a += " --config " FLEXARM_SOURCE_DIR "/" + f.config;
  return a;
}

std::string caseName(const Fault& f) {
  return f.service + (f.stop_ms > 0 ? "_stopped" : "") + (f.adjoint_trials ? "_model_free" : "");
}

// Sends `sig` to this run's flexarm-`service` only (the binary path and the test's domain id);
// pkill's exit status (0: a process was signalled).
int signalService(const std::string& service, int domain, const char* sig) {
  const std::string cmd = std::string("pkill -") + sig + " -f '^" FLEXARM_BIN_DIR "/flexarm-" +
                          service + " .*--domain " + std::to_string(domain) + " '";
  return std::system(cmd.c_str());
}

// Stops this run's plant (SIGSTOP) inside a trial, so that a fault injected then is one of the
// middle of that trial whatever the machine's load: waits for its log's "trial k started"
// (k from `first`), `delay_ms` more, stops it, and reads the log again; if the trial completed
// meanwhile, lets the plant go on and tries trial k + 1. Returns the trial the plant is stopped
// in, or -1 when none started within 60 s (the plant is then running). In lockstep the
// loop waits for the stopped plant; the caller sends SIGCONT (or SIGKILL).
int stopPlantInTrial(const fs::path& log, int first, int delay_ms, int domain) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  for (int k = first; std::chrono::steady_clock::now() < deadline; ++k) {
    const std::string started = "plant 0: trial " + std::to_string(k) + " started";
    const std::string ended = "plant 0: trial " + std::to_string(k) + " completed";
    while (flexarm::e2e::readFile(log).find(started) == std::string::npos) {
      if (std::chrono::steady_clock::now() > deadline) return -1;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    if (signalService("plant", domain, "STOP") != 0) return -1;
    // The plant logs a trial's end after publishing its record, so a trial whose end is not in
    // the log is not over (but for the microseconds between the two).
    if (flexarm::e2e::readFile(log).find(ended) == std::string::npos) return k;
    signalService("plant", domain, "CONT");
  }
  return -1;
}

// Trials the supervisor repeated, from flexarm-run's output.
int repeatsIn(const std::string& output) {
  int repeats = 0;
  for (std::size_t at = output.find("; repeating"); at != std::string::npos;
       at = output.find("; repeating", at + 1))
    ++repeats;
  return repeats;
}

// After a failure: what the recorder and the restarted services discovered, and the end of
// their logs (the run's folder is removed by the next run of the case).
void showLogs(const fs::path& logs, const std::vector<std::string>& restarted) {
  std::vector<std::string> names = restarted;
  if (std::find(names.begin(), names.end(), "recorder") == names.end())
    names.push_back("recorder");
  for (const std::string& name : names) {
    std::ifstream in(logs / (name + ".log"));
    std::vector<std::string> lines;
    for (std::string line; std::getline(in, line);)
      if (line.find("debug") == std::string::npos || line.find("dds: participant") != std::string::npos)
        lines.push_back(line);
    std::cout << "--- " << name << ".log: discovered participants and every line above debug "
              << "(last 60) ---\n";
    for (std::size_t i = lines.size() > 60 ? lines.size() - 60 : 0; i < lines.size(); ++i)
      std::cout << lines[i] << "\n";
  }
}

// The services of a case: "learner+recorder" is two at once.
std::vector<std::string> servicesOf(const Fault& f) {
  std::vector<std::string> out;
  std::stringstream in(f.service);
  for (std::string s; std::getline(in, s, '+');) out.push_back(s);
  return out;
}

// The undisturbed run of a case, on its own domain and folder: ctest runs the cases in
// separate processes, possibly at the same time.
RunResult reference(const Fault& f) {
  return runFlexarm("faults_reference_" + caseName(f), f.domain + 10, args(f));
}

// Adds (or replaces) one case in the report file; ctest runs each case in its own process.
void writeReport(const std::string& name, const nlohmann::json& entry) {
  nlohmann::json all = nlohmann::json::object();
  if (std::ifstream in{FLEXARM_FAULTS_REPORT}) {
    all = nlohmann::json::parse(in, nullptr, false);
    if (!all.is_object()) all = nlohmann::json::object();
  }
  all[name] = entry;
  std::ofstream(FLEXARM_FAULTS_REPORT) << all.dump(2) << "\n";
}

// Runs the experiment with `f` injected and checks it against the undisturbed run.
void runWithFault(const Fault& f) {
  const RunResult ref = reference(f);
  ASSERT_EQ(ref.status, 0) << ref.output;

  const std::regex progress(f.after_trial < 0
                                ? std::string("^all services up")
                                : "^trial " + std::to_string(f.after_trial) + " of ");
  bool killed = false;
  double killed_at = -1.0;
  int pkill_status = -1;
  const auto t0 = std::chrono::steady_clock::now();
  const std::string name = "faults_" + caseName(f);
  // Only this run's processes: the binary path and this test's domain id.
  const std::vector<std::string> services = servicesOf(f);
  const auto signal = [&](const char* sig) {
    int status = 0;
    for (const std::string& service : services)
      if (const int st = signalService(service, f.domain, sig); st != 0) status = st;
    return status;
  };
  // Debug logging: the services' logs then show whom each discovered and when (showLogs).
  const fs::path plant_log = fs::path(::testing::TempDir()) / ("flexarm_" + name) / "logs" /
                             "plant.log";
  const bool plant_killed =
      std::find(services.begin(), services.end(), "plant") != services.end();
  int repeat = -1;  // the trial the fault landed in (mid_trial)
  const RunResult run = runFlexarm(name, f.domain, args(f) + " --log-level debug", 240,
                                   [&](const std::string& line) {
    if (killed || !std::regex_search(line, progress)) return;
    if (f.mid_trial) {
      repeat = stopPlantInTrial(plant_log, f.after_trial + 1, f.delay_ms, f.domain);
      if (repeat < 0) {
        killed = true;  // pkill_status stays -1: reported below
        return;
      }
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(f.delay_ms));
    }
    pkill_status = signal(f.stop_ms > 0 ? "STOP" : "KILL");
    if (f.mid_trial && !plant_killed) signalService("plant", f.domain, "CONT");
    killed = true;
    killed_at = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (f.stop_ms > 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(f.stop_ms));
      if (signal("CONT") != 0) pkill_status = -2;
    }
  });
  ASSERT_TRUE(killed) << "the progress line '" << f.after_trial << "' never came\n" << run.output;
  ASSERT_FALSE(f.mid_trial && repeat < 0) << "the plant could not be stopped inside a trial\n"
                                         << run.output;
  ASSERT_EQ(pkill_status, 0) << "no flexarm-" << f.service << " process(es) on domain " << f.domain;
  ASSERT_EQ(run.status, 0) << run.output;
  ASSERT_TRUE(run.summary.is_object()) << run.output;
  EXPECT_TRUE(run.summary["completed"].get<bool>());
  if (f.stop_ms == 0) {
    // Each restarted once, by flexarm-run, and the experiment completed.
    EXPECT_EQ(run.summary["restarts"].get<std::size_t>(), services.size()) << run.output;
    ASSERT_EQ(run.summary["restart_log"].size(), services.size()) << run.summary.dump(2);
    std::set<std::string> restarted;
    for (const auto& entry : run.summary["restart_log"]) {
      restarted.insert(entry["service"].get<std::string>());
      EXPECT_EQ(entry["exit_status"], 128 + 9);  // SIGKILL
    }
    EXPECT_EQ(restarted, std::set<std::string>(services.begin(), services.end()));
  } else {
    EXPECT_EQ(run.summary["restarts"].get<int>(), 0) << run.output;
  }

  // The same trial table (lockstep: the same samples, the same arithmetic; 1e-12 relative
  // allows only for printing and reading back through JSON).
  const auto& got = run.summary["trials"];
  const auto& want = ref.summary["trials"];
  ASSERT_EQ(got.size(), static_cast<std::size_t>(f.iterations + 1));
  ASSERT_EQ(want.size(), got.size());
  ASSERT_EQ(run.summary["adjoint_trials"].size(),
            static_cast<std::size_t>(f.adjoint_trials ? f.iterations : 0));
  ASSERT_EQ(ref.summary["adjoint_trials"].size(), run.summary["adjoint_trials"].size());
  int differing = 0;
  for (const char* table : {"trials", "adjoint_trials"}) {
    const auto& g = run.summary[table];
    const auto& w = ref.summary[table];
    for (std::size_t k = 0; k < g.size(); ++k) {
      for (const char* key : {"max_error_encoder", "max_error_estimate", "rms_error_encoder",
                              "rms_error_estimate", "ratio"}) {
        const double a = g[k][key].get<double>(), b = w[k][key].get<double>();
        if (std::abs(a - b) > 1e-12 * std::abs(b)) ++differing;
        EXPECT_NEAR(a, b, 1e-12 * std::abs(b)) << table << " " << k << " " << key;
      }
    }
  }

  // What the recorder stored: intact, complete, and equal to the undisturbed run's.
  Db db(run.out / "run.db");
  EXPECT_EQ(db.text("PRAGMA integrity_check"), "ok");
  db.scalar("ATTACH DATABASE '" + (ref.out / "run.db").string() + "' AS ref");
  int lost_rows = 0;
  const int n = f.samples;
  for (int k = 0; k <= f.lastTrial(); ++k) {
    SCOPED_TRACE("trial " + std::to_string(k));
    const std::string w = " WHERE plant_id = 0 AND trial = " + std::to_string(k) + " AND " +
                          flexarm::e2e::usedAttempt();
    const double sensor = db.scalar("SELECT COUNT(*) FROM main.sensor" + w);
    const double command = db.scalar("SELECT COUNT(*) FROM main.command" + w);
    const double estimate = db.scalar("SELECT COUNT(*) FROM main.estimate" + w);
    const double applied = db.scalar("SELECT COUNT(*) FROM main.applied_input" + w);
    EXPECT_EQ(sensor, n + 1);
    EXPECT_EQ(command, n);
    EXPECT_EQ(estimate, n + 1);
    EXPECT_EQ(applied, n);
    lost_rows += static_cast<int>((n + 1 - sensor) + (n - command) + (n + 1 - estimate) +
                                  (n - applied));
  }
  // Row by row against the undisturbed run, trial by trial between the two used attempts (a
  // repeated trial's used attempt is a later one here than there); each side is looked up by
  // its full key (plant_id, trial, attempt, idx).
  double sensor_diff = 0.0, applied_diff = 0.0, command_diff = 0.0;
  for (int k = 0; k <= f.lastTrial(); ++k) {
    const std::string t = std::to_string(k);
    const auto used = [&](const std::string& schema) {
      return std::to_string(static_cast<long>(db.scalar(
          "SELECT attempt FROM " + schema + ".attempt WHERE plant_id = 0 AND trial = " + t +
          " AND status = 'used'")));
    };
    const std::string on = " ON b.plant_id = a.plant_id AND b.trial = a.trial AND b.idx = a.idx"
                           " AND b.attempt = " + used("ref") + " WHERE a.plant_id = 0 AND "
                           "a.trial = " + t + " AND a.attempt = " + used("main") + " AND (";
    sensor_diff += db.scalar("SELECT COUNT(*) FROM main.sensor a JOIN ref.sensor b" + on +
                             "a.theta_m <> b.theta_m OR a.arm_acc <> b.arm_acc OR "
                             "a.theta_a_encoder <> b.theta_a_encoder)");
    applied_diff += db.scalar("SELECT COUNT(*) FROM main.applied_input a JOIN "
                              "ref.applied_input b" + on + "a.u <> b.u)");
    // The commands too (their sensor stamps are clock times, different in every run).
    command_diff += db.scalar(
        "SELECT COUNT(*) FROM main.command a JOIN ref.command b" + on +
        "a.u <> b.u OR a.u_fb <> b.u_fb OR a.u_ilc <> b.u_ilc OR a.sensor_stamp_ns = 0)");
  }
  EXPECT_EQ(sensor_diff, 0);
  EXPECT_EQ(applied_diff, 0);
  EXPECT_EQ(command_diff, 0);
  // U(0) .. U(K+1), bit for bit (U(K+1) is the input the learner computes from the last trial).
  const double inputs = db.scalar("SELECT COUNT(*) FROM main.ilc_input WHERE plant_id = 0");
  const double input_diff = db.scalar("SELECT COUNT(*) FROM main.ilc_input a JOIN ref.ilc_input b "
                                      "USING (plant_id, iteration, idx) WHERE a.u <> b.u");
  EXPECT_EQ(inputs, (f.lastTrial() + 2) * n);
  EXPECT_EQ(input_diff, 0);
  // One row per trial and record: nothing stored twice, no trial missing.
  EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM trial WHERE plant_id = 0"), f.lastTrial() + 1);
  EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM plant_trial WHERE plant_id = 0 AND trial >= 0 AND " +
                      flexarm::e2e::usedAttempt()),
            f.lastTrial() + 1);
  // What did not come live and came from the records ("sensor=S,command=C,estimate=E").
  const std::string filled = db.text("SELECT value FROM meta WHERE key = 'filled_rows'");
  std::smatch filled_commands;
  ASSERT_TRUE(std::regex_search(filled, filled_commands, std::regex("command=([0-9]+)")))
      << filled;
  // (With the recorder stopped, Fast DDS either drops what its history cannot hold, and the
  // records fill it, or holds the lockstep loop back until the recorder goes on; either way
  // nothing may be missing. The report says which.)
  const std::string missing = db.text("SELECT value FROM meta WHERE key = 'missing_trials'");
  EXPECT_EQ(missing, "");

  if (f.mid_trial) {
    // The trial the fault landed in was repeated: its used attempt is a later one, and every
    // earlier attempt is kept and marked (aborted, or incomplete when no record of its end
    // came), none of it used. Every other trial ran once.
    SCOPED_TRACE("the fault landed in trial " + std::to_string(repeat));
    const std::string k = std::to_string(repeat);
    EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM attempt WHERE plant_id = 0 AND trial <> " + k +
                        " AND trial >= 0 AND attempt > 1"),
              0);
    EXPECT_GE(db.scalar("SELECT attempt FROM attempt WHERE plant_id = 0 AND trial = " + k +
                        " AND status = 'used'"),
              2);
    EXPECT_GE(db.scalar("SELECT COUNT(*) FROM attempt WHERE plant_id = 0 AND trial = " + k +
                        " AND status IN ('aborted', 'incomplete')"),
              1);
    EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM attempt WHERE plant_id = 0 AND trial = " + k +
                        " AND status = 'used'"),
              1);
    EXPECT_EQ(db.scalar("SELECT attempt FROM trial WHERE plant_id = 0 AND iteration = " + k),
              db.scalar("SELECT attempt FROM attempt WHERE plant_id = 0 AND trial = " + k +
                        " AND status = 'used'"));
  }

  if (::testing::Test::HasFailure()) showLogs(run.out / "logs", services);

  const int repeats = repeatsIn(run.output);
  writeReport(caseName(f), {
      {"killed", [&] {
         std::string all;
         for (const std::string& service : services) all += (all.empty() ? "" : ", ") + ("flexarm-" + service);
         return all;
       }()},
      {"signal", f.stop_ms > 0 ? "SIGSTOP " + std::to_string(f.stop_ms) + " ms, SIGCONT"
                               : std::string("SIGKILL")},
      {"when", (f.mid_trial ? "trial " + std::to_string(repeat) + " start"
                : f.after_trial < 0 ? std::string("start")
                                    : "after trial " + std::to_string(f.after_trial)) +
                   " + " + std::to_string(f.delay_ms) + " ms"},
      {"killed_at_s", killed_at},
      {"restarted_at_s", f.stop_ms > 0 ? nlohmann::json(nullptr)
                                       : run.summary["restart_log"][0]["at_s"]},
      {"trials_repeated", repeats},
      {"lost", {{"missing_trials", missing},
                {"missing_rows", lost_rows},
                {"trial_metrics_differing", differing},
                {"sensor_values_differing", sensor_diff},
                {"applied_inputs_differing", applied_diff},
                {"commands_differing", command_diff},
                {"ilc_input_values_differing", input_diff}}},
      {"filled_from_records", filled},
      {"final_ratio", run.summary["final_ratio"]},
      {"final_ratio_undisturbed", ref.summary["final_ratio"]},
      {"elapsed_s", run.seconds},
      {"elapsed_s_undisturbed", ref.seconds}});
}

TEST(FaultsE2E, LearnerKilledResumesFromItsState) { runWithFault(killed("learner", 3, 0, 201)); }

// The model_free law (deploy/config/model_free.yaml, 10 learning iterations in 21 trials):
// the learner killed after learning trial 2, while it waits for (or has just had) the adjoint
// trial 3 it asked for, resumes from its persisted state (version 2: the pending E of trial 2)
// and publishes the same adjoint input again; the run ends as the undisturbed one does, every
// U bit for bit. Domains 167 and 177.
TEST(FaultsE2E, LearnerKilledAroundAnAdjointTrialResumesFromItsState) {
  Fault f = killed("learner", 2, 0, 167);
  f.config = "deploy/config/model_free.yaml";
  f.iterations = 10;
  f.adjoint_trials = true;
  runWithFault(f);
}

TEST(FaultsE2E, ControllerKilledMidTrialTheTrialIsRepeated) {
  runWithFault(killedInTrial("controller", 3, 15, 202));
}

TEST(FaultsE2E, RecorderKilledBackFillsWhatItMissed) { runWithFault(killed("recorder", 2, 0, 203)); }

TEST(FaultsE2E, PlantKilledMidTrialTheOthersHoldAndContinue) {
  runWithFault(killedInTrial("plant", 5, 15, 204));
}

// The learner's host goes down in a two-host set-up (docs/deployment.md): the learner and the
// recorder are killed together, and both resume.
TEST(FaultsE2E, LearnerAndRecorderKilledTogetherBothResume) {
  runWithFault(killed("learner+recorder", 3, 0, 206));
}

// The loop's host goes down: the plant and the controller are killed together in the middle
// of trial 4. Both restart; the supervisor repeats the trial as attempt 2, and the run ends as
// the undisturbed one does.
TEST(FaultsE2E, PlantAndControllerKilledTogetherTheTrialIsRepeated) {
  runWithFault(killedInTrial("plant+controller", 4, 15, 208));
}

// The recorder is away while a trial is repeated: it is killed together with the plant in the
// middle of trial 4 (the plant's restart makes the supervisor repeat the trial it lost, as
// attempt 2, while the recorder restarts). The restarted recorder gets attempt 1's samples
// and controls from before and attempt 2's live and from the records; the two stay apart
// (nothing of attempt 1 among the trial's rows), and attempt 1 stays in the database marked
// as not used. (The plant rather than the controller: a controller killed between two trials
// only delays the next START, and no trial is repeated.)
TEST(FaultsE2E, RecorderRestartedAcrossARepeatKeepsTheAttemptsApart) {
  runWithFault(killedInTrial("plant+recorder", 4, 15, 209));
}

// A one-minute trial at 1 kHz (N = 60000) with the recorder stopped for 2 s, 1.5 s into it:
// the live samples that pass it by are filled from the trial records.
TEST(FaultsE2E, RecorderStoppedMidTrialLosesNothing) {
  Fault f{"recorder", -1, 1500, 205, 2000, "deploy/config/long_trial.yaml", 0, 60000};
  runWithFault(f);
}

// The realtime clock (62.5 Hz, as the report's rig): the plant does not wait for a command.
// With the controller killed 1.5 s into trial 0, two samples in a row get no command, the
// plant applies 0 V and aborts the trial (max_missed_in_row 2); flexarm-run restarts the
// controller and the supervisor repeats the trial. Not compared bit for bit with another run
// (realtime timing differs run to run); about 25 s of wall time.
TEST(FaultsE2E, ControllerKilledRealtimeZeroVoltWithinTwoSamplesAndTheTrialIsRepeated) {
  constexpr int kDomain = 207;
  bool killed = false;
  double killed_at = -1.0;
  const auto t0 = std::chrono::steady_clock::now();
  const RunResult run = runFlexarm(
      "faults_controller_realtime", kDomain, "--skip-identify --iterations 2 --realtime", 240,
      [&](const std::string& line) {
        if (killed || line.rfind("all services up", 0) != 0) return;
        std::this_thread::sleep_for(std::chrono::milliseconds(1500));
        killed = signalService("controller", kDomain, "KILL") == 0;
        killed_at = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      });
  ASSERT_TRUE(killed) << run.output;
  ASSERT_EQ(run.status, 0) << run.output;
  ASSERT_TRUE(run.summary.is_object()) << run.output;
  EXPECT_TRUE(run.summary["completed"].get<bool>());
  EXPECT_EQ(run.summary["clock"], "realtime");
  EXPECT_EQ(run.summary["restarts"].get<int>(), 1) << run.output;
  ASSERT_EQ(run.summary["restart_log"].size(), 1u);
  EXPECT_EQ(run.summary["restart_log"][0]["service"], "controller");

  // The plant: 0 V at the second sample in a row without a command, and the trial aborted.
  const std::string plant = flexarm::e2e::readFile(run.out / "logs" / "plant.log");
  std::smatch abort;
  ASSERT_TRUE(std::regex_search(
      plant, abort,
      std::regex(R"(trial 0 aborted after (\d+) samples .*no command for 2 samples in a row )"
                 R"(\(up to t = (\d+)\): 0 V applied)")))
      << plant;
  EXPECT_GT(std::stoi(abort[2].str()), 0);
  EXPECT_GE(repeatsIn(run.output), 1) << run.output;

  // The repeat completed trial 0 from its start; every trial is complete in run.db.
  Db db(run.out / "run.db");
  EXPECT_EQ(db.text("PRAGMA integrity_check"), "ok");
  EXPECT_EQ(db.scalar("SELECT COUNT(*) FROM trial WHERE plant_id = 0"), 3);
  int missing_rows = 0;
  for (int k = 0; k <= 2; ++k) {
    SCOPED_TRACE("trial " + std::to_string(k));
    const std::string w = " WHERE plant_id = 0 AND trial = " + std::to_string(k) + " AND " +
                          flexarm::e2e::usedAttempt();
    const double sensor = db.scalar("SELECT COUNT(*) FROM sensor" + w);
    const double command = db.scalar("SELECT COUNT(*) FROM command" + w);
    const double applied = db.scalar("SELECT COUNT(*) FROM applied_input" + w);
    EXPECT_EQ(sensor, kN + 1);
    EXPECT_EQ(command, kN);
    EXPECT_EQ(applied, kN);
    missing_rows += static_cast<int>((kN + 1 - sensor) + (kN - command) + (kN - applied));
    EXPECT_EQ(db.text("SELECT outcome FROM plant_trial" + w), "completed");
  }
  const std::string missing = db.text("SELECT value FROM meta WHERE key = 'missing_trials'");
  EXPECT_EQ(missing, "");
  // At least the repeat of trial 0 (this VM can stall the loop for two periods now and then,
  // which aborts a realtime trial too, docs/real-time.md).
  EXPECT_GE(db.scalar("SELECT COUNT(*) FROM control WHERE plant_id = 0 AND trial = 0 AND "
                      "command = 'start'"),
            2);
  const double ratio = run.summary["final_ratio"].get<double>();
  EXPECT_GT(ratio, 0.0);
  EXPECT_LT(ratio, 0.2);  // two learning trials: about 11 % (lockstep 10.6 %)

  writeReport("controller_realtime", {
      {"killed", "flexarm-controller"},
      {"signal", "SIGKILL (realtime clock)"},
      {"when", "start + 1500 ms"},
      {"killed_at_s", killed_at},
      {"restarted_at_s", run.summary["restart_log"][0]["at_s"]},
      {"trials_repeated", repeatsIn(run.output)},
      {"zero_volt_at_sample", std::stoi(abort[2].str())},
      // No undisturbed run to compare values with: realtime timing differs run to run.
      {"lost", {{"missing_trials", missing}, {"missing_rows", missing_rows}}},
      {"final_ratio", ratio},
      {"final_ratio_undisturbed", nullptr},
      {"elapsed_s", run.seconds}});
}

}  // namespace
