// flexarm-run: runs the full experiment as independent processes on a private DDS domain.
//
//   flexarm-run --bin-dir DIR --root DIR [--config FILE] [--realtime] [--iterations K]
//               [--out DIR] [--domain ID] [--timeout S]
//
// Starts recorder, learner, estimator, controller, plant and supervisor; the supervisor's
// progress goes to stdout, every other service logs to OUT/logs/<name>.log. When the supervisor
// finishes, the others are stopped, the trial table is printed and OUT/summary.json written.
// Exit status: 0 when every trial completed and was recorded, 1 otherwise, 2 for a bad config,
// 130 when interrupted.
#include <CLI/CLI.hpp>
#include <csignal>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <thread>

#include "config/experiment_config.hpp"
#include "run/process_group.hpp"
#include "run/run_summary.hpp"

namespace fs = std::filesystem;

namespace {

std::atomic<bool> g_interrupted{false};
extern "C" void onSignal(int) { g_interrupted.store(true); }

std::string timestamp() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", std::localtime(&t));
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"flexarm-run: the simulated ILC experiment, one process per service"};
  std::string bin_dir, root, config_path, out_dir, profile, participant_profile;
  bool realtime = false;
  int iterations = -1;
  int domain = -1;
  double timeout_s = 600.0;
  app.add_option("--bin-dir", bin_dir, "where the service binaries are")->required();
  app.add_option("--root", root, "source tree (default config, profiles, results/)")->required();
  app.add_option("--config", config_path, "experiment YAML (default deploy/config/paper.yaml)");
  app.add_flag("--realtime", realtime, "plant on a periodic timer at T instead of lockstep");
  app.add_option("--iterations", iterations, "learning trials (default ilc.iterations)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--out", out_dir, "results folder (default results/<timestamp>)");
  app.add_option("--domain", domain, "DDS domain id (default: derived from the process id)")
      ->check(CLI::Range(0, 232));
  app.add_option("--profile", profile, "Fast DDS XML profiles (default deploy/profiles/flexarm.xml)");
  app.add_option("--participant-profile", participant_profile,
                 "participant profile (default flexarm_participant_loopback: this host only)");
  app.add_option("--timeout", timeout_s, "give up after this many seconds")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  if (config_path.empty()) config_path = root + "/deploy/config/paper.yaml";
  if (profile.empty()) profile = root + "/deploy/profiles/flexarm.xml";
  if (participant_profile.empty()) participant_profile = "flexarm_participant_loopback";
  flexarm::ExperimentConfig cfg;
  try {
    cfg = flexarm::loadExperimentConfig(config_path);
  } catch (const flexarm::ConfigError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  }
  const int K = iterations >= 0 ? iterations : cfg.ilc.iterations;
  if (domain < 0) domain = 20 + static_cast<int>(getpid() % 200);
  if (out_dir.empty()) out_dir = root + "/results/" + timestamp();
  const fs::path out = fs::absolute(out_dir);
  fs::create_directories(out / "logs");
  fs::copy_file(config_path, out / "config.yaml", fs::copy_options::overwrite_existing);
  const fs::path db = out / "run.db";
  fs::remove(db);

  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);

  const std::vector<std::string> common = {
      "--config", fs::absolute(config_path).string(), "--domain", std::to_string(domain),
      "--profile", fs::absolute(profile).string(), "--participant-profile", participant_profile};
  auto spec = [&](const std::string& name, std::vector<std::string> extra, bool to_stdout) {
    flexarm::run::ProcessSpec s;
    s.name = name;
    s.argv = {bin_dir + "/flexarm-" + name};
    s.argv.insert(s.argv.end(), common.begin(), common.end());
    s.argv.insert(s.argv.end(), extra.begin(), extra.end());
    if (!to_stdout) s.log_file = (out / "logs" / (name + ".log")).string();
    return s;
  };

  std::printf("flexarm-run: %d learning trials, %s clock, domain %d, results in %s\n", K,
              realtime ? "realtime" : "lockstep", domain, out.c_str());
  std::fflush(stdout);
  const auto t0 = std::chrono::steady_clock::now();
  flexarm::run::ProcessGroup group;
  int supervisor_code = -1;
  std::vector<std::string> died;
  try {
    const std::vector<std::string> env = {"FASTRTPS_DEFAULT_PROFILES_FILE=" +
                                          fs::absolute(profile).string()};
    group.start(spec("recorder", {"--db", db.string()}, false), env);
    group.start(spec("learner", {}, false), env);
    group.start(spec("estimator", {}, false), env);
    group.start(spec("controller", {}, false), env);
    group.start(spec("plant", {"--clock", realtime ? "realtime" : "lockstep"}, false), env);
    group.start(spec("supervisor", {"--iterations", std::to_string(K)}, true), env);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "flexarm-run: %s\n", e.what());
    return 1;
  }

  while (supervisor_code < 0 && !g_interrupted.load()) {
    for (const auto& e : group.poll()) {
      if (e.name == "supervisor") {
        supervisor_code = e.code;
      } else if (e.code != 0) {
        died.push_back(e.name);
        std::fprintf(stderr, "flexarm-run: %s exited early with status %d (see %s)\n",
                     e.name.c_str(), e.code, (out / "logs" / (e.name + ".log")).c_str());
      }
    }
    if (std::chrono::steady_clock::now() - t0 > std::chrono::duration<double>(timeout_s)) {
      std::fprintf(stderr, "flexarm-run: no result after %.0f s, stopping\n", timeout_s);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  // The services finish by themselves on EXPERIMENT_DONE; the recorder flushes first.
  const auto wait_until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (group.runningCount() > 0 && std::chrono::steady_clock::now() < wait_until &&
         !g_interrupted.load()) {
    for (const auto& e : group.poll())
      if (e.code != 0) died.push_back(e.name);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  for (const auto& e : group.stopAll(std::chrono::milliseconds(3000)))
    std::fprintf(stderr, "flexarm-run: stopped %s (status %d)\n", e.name.c_str(), e.code);
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (g_interrupted.load()) {
    std::fprintf(stderr, "flexarm-run: interrupted; partial results in %s\n", out.c_str());
  }

  flexarm::run::RunSummary summary;
  try {
    summary = flexarm::run::readRunSummary(db.string(), 0);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "flexarm-run: cannot read %s: %s\n", db.c_str(), e.what());
  }
  summary.iterations = K;
  summary.clock = realtime ? "realtime" : "lockstep";
  summary.domain_id = domain;
  summary.elapsed_s = elapsed;
  summary.config = fs::absolute(config_path).string();
  summary.completed = supervisor_code == 0 && !g_interrupted.load() &&
                      static_cast<int>(summary.trials.size()) == K + 1;
  std::printf("\n%s", flexarm::run::formatTrialTable(summary).c_str());
  std::ofstream(out / "summary.json") << flexarm::run::toJson(summary).dump(2) << "\n";
  std::printf("\n%s in %.1f s; database %s, summary %s\n",
              summary.completed ? "completed" : "NOT completed", elapsed, db.c_str(),
              (out / "summary.json").c_str());
  if (g_interrupted.load()) return 130;
  return summary.completed ? 0 : 1;
}
