// flexarm-bench-loop: the distributed loop against the floor of Fast DDS, in one run.
//
//   flexarm-bench-loop --bin-dir DIR --root DIR [--rate HZ] [--seconds S] [--budget F] ...
//
// 1. The floor: a bare Fast DDS ping-pong between two processes of this binary (--role ping,
//    --role pong; ping_pong.hpp) at the loop's rate, for S seconds, with the loop's message
//    types, QoS profiles and participant profile, both SCHED_FIFO like the loop's processes.
// 2. The loop: every service (recorder, learner, estimator, controller, plant with
//    --clock realtime, supervisor) on the configuration with sample_time = 1 / rate, in trials
//    of --trial-seconds until S seconds of loop have run; the plant logs every sample's timing
//    (--latency-log), read at the end.
// Prints one JSON object on stdout: rate_hz, loop and floor (p50_us, p90_us, p99_us, max_us,
// samples), ratio_p99 (loop / floor), misses (and their fraction, the longest run), the load
// average when the run started and ended. Progress goes to stderr, the services' logs to
// OUT/logs/. Exit status 0 when both parts ran, 1 otherwise, 2 for bad options.
#include <CLI/CLI.hpp>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <thread>

#include "bench_loop/latency_stats.hpp"
#include "bench_loop/ping_pong.hpp"
#include "config/experiment_config.hpp"
#include "node/realtime.hpp"
#include "run/process_group.hpp"

namespace fs = std::filesystem;
using flexarm::bench::PingPongOptions;

namespace {

nlohmann::json loadAverage() {
  std::ifstream in("/proc/loadavg");
  double a = 0, b = 0, c = 0;
  in >> a >> b >> c;
  return nlohmann::json::array({a, b, c});
}

nlohmann::json toJson(const flexarm::bench::LatencySummary& s) {
  return {{"p50_us", s.p50_us}, {"p90_us", s.p90_us}, {"p99_us", s.p99_us},
          {"max_us", s.max_us}, {"samples", s.samples}};
}

void progress(const std::string& line) {
  std::fprintf(stderr, "[bench-loop] %s\n", line.c_str());
  std::fflush(stderr);
}

// Waits for the process `name` of `group` to exit (or until `timeout`); returns its code or -1.
int waitFor(flexarm::run::ProcessGroup& group, const std::string& name,
            std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    for (const auto& e : group.poll()) {
      if (e.name == name) return e.code;
      if (e.code != 0) progress(e.name + " exited with status " + std::to_string(e.code));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return -1;
}

std::vector<std::string> floorArgs(const PingPongOptions& o) {
  std::vector<std::string> a = {
      "--domain", std::to_string(o.domain_id), "--profile", o.profile_file,
      "--participant-profile", o.participant_profile, "--rate", std::to_string(o.rate_hz),
      "--seconds", std::to_string(o.seconds), "--transport", o.transport, "--data-sharing",
      o.data_sharing, "--reliability", o.reliability, "--wake", o.wake, "--rt-priority",
      std::to_string(o.rt_priority)};
  if (o.loans) a.push_back("--loans");
  return a;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"flexarm-bench-loop: the realtime loop's latency against a bare Fast DDS "
               "ping-pong, in one run"};
  PingPongOptions floor;
  std::string bin_dir, root, config_path, out_dir, role, rtt_file, answer = "listener";
  double budget = 0.5;
  double trial_seconds = 6.0;
  bool skip_floor = false;
  bool skip_loop = false;
  int domain = -1;
  app.add_option("--bin-dir", bin_dir, "where the service binaries are");
  app.add_option("--root", root, "source tree (default config and profiles)");
  app.add_option("--rate", floor.rate_hz, "loop rate [Hz]")->capture_default_str();
  app.add_option("--seconds", floor.seconds, "seconds of loop, and of floor")
      ->capture_default_str();
  app.add_option("--budget", budget, "the plant's apply point, as a fraction of the period")
      ->check(CLI::Range(0.01, 0.99))
      ->capture_default_str();
  app.add_option("--trial-seconds", trial_seconds,
                 "length of one trial of the loop (the loop runs ceil(seconds / this) trials)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--config", config_path, "base experiment (default deploy/config/paper.yaml)");
  app.add_option("--out", out_dir, "folder for logs, database and the plant's latency log "
                                   "(default results/bench-loop-<pid>)");
  app.add_option("--domain", domain, "DDS domain id (default: derived from the process id)")
      ->check(CLI::Range(0, 232));
  app.add_option("--profile", floor.profile_file, "Fast DDS XML profiles");
  app.add_option("--participant-profile", floor.participant_profile, "participant profile")
      ->capture_default_str();
  app.add_option("--answer", answer, "controller: answer in the listener or the loop thread")
      ->check(CLI::IsMember({"listener", "loop"}))
      ->capture_default_str();
  app.add_option("--rt-priority", floor.rt_priority,
                 "SCHED_FIFO priority of plant, controller and both floor processes (0: none)")
      ->check(CLI::Range(0, 99))
      ->capture_default_str();
  app.add_flag("--skip-floor", skip_floor, "run only the loop");
  app.add_flag("--skip-loop", skip_loop, "run only the floor");
  // Variants of the floor (README, "Real time").
  app.add_option("--transport", floor.transport, "floor: default | udp (no shared memory)")
      ->capture_default_str();
  app.add_option("--data-sharing", floor.data_sharing, "floor: profile | off")
      ->capture_default_str();
  app.add_option("--reliability", floor.reliability, "floor: profile | best_effort")
      ->capture_default_str();
  app.add_option("--wake", floor.wake, "floor: listener | waitset")->capture_default_str();
  app.add_flag("--loans", floor.loans, "floor: zero-copy loans on both sides");
  // The floor's two processes.
  app.add_option("--role", role, "internal: ping | pong")->group("");
  app.add_option("--rtt-file", rtt_file, "internal: where ping writes its round trips")
      ->group("");
  CLI11_PARSE(app, argc, argv);

  try {
    floor.validate();
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "flexarm-bench-loop: %s\n", e.what());
    return 2;
  }
  if (domain >= 0) floor.domain_id = domain;

  if (!role.empty()) {
    try {
      flexarm::node::enterRealtime(floor.rt_priority, "bench-loop " + role);
      if (role == "pong") {
        flexarm::bench::runPong(floor);
        return 0;
      }
      const std::vector<std::int64_t> rtt = flexarm::bench::runPing(floor);
      std::ofstream out(rtt_file, std::ios::binary);
      out.write(reinterpret_cast<const char*>(rtt.data()),
                static_cast<std::streamsize>(rtt.size() * sizeof(std::int64_t)));
      return out ? 0 : 1;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "flexarm-bench-loop %s: %s\n", role.c_str(), e.what());
      return 1;
    }
  }

  if (bin_dir.empty() || root.empty()) {
    std::fprintf(stderr, "flexarm-bench-loop: --bin-dir and --root are required\n");
    return 2;
  }
  if (config_path.empty()) config_path = root + "/deploy/config/paper.yaml";
  if (floor.profile_file.empty()) floor.profile_file = root + "/deploy/profiles/flexarm.xml";
  floor.profile_file = fs::absolute(floor.profile_file).string();
  if (domain < 0) floor.domain_id = 200 + static_cast<int>(getpid() % 30);
  const fs::path out =
      fs::absolute(out_dir.empty() ? root + "/results/bench-loop-" + std::to_string(getpid())
                                   : out_dir);
  fs::create_directories(out / "logs");

  // The loop's experiment: sample_time = 1 / rate, trials of trial_seconds.
  const double T = 1.0 / floor.rate_hz;
  const int trials = static_cast<int>(std::ceil(floor.seconds / trial_seconds - 1e-9));
  const fs::path cfg_path = out / "config.yaml";
  try {
    YAML::Node doc = YAML::LoadFile(config_path);
    doc["sample_time"] = T;
    doc["reference"]["duration"] = trial_seconds;
    doc["ilc"]["iterations"] = trials - 1;
    // The loop runs learning trials only: no identification stage (its own sample count
    // would not fit at a fast rate).
    if (doc["identification"]) doc.remove("identification");
    std::ofstream(cfg_path) << YAML::Dump(doc) << "\n";
    const flexarm::ExperimentConfig cfg = flexarm::loadExperimentConfig(cfg_path.string());
    if (cfg.trialSamples() + 1 > 65536)
      throw flexarm::ConfigError("reference.duration",
                                 "a trial of " + std::to_string(cfg.trialSamples()) +
                                     " samples does not fit the IDL bound 65536: lower "
                                     "--trial-seconds");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "flexarm-bench-loop: %s\n", e.what());
    return 2;
  }

  nlohmann::json result;
  result["rate_hz"] = floor.rate_hz;
  result["seconds"] = floor.seconds;
  result["budget_us"] = budget * T * 1e6;
  result["load_average_start"] = loadAverage();
  const std::string self = fs::canonical("/proc/self/exe").string();
  const std::vector<std::string> env = {"FASTRTPS_DEFAULT_PROFILES_FILE=" + floor.profile_file};
  bool ok = true;

  flexarm::bench::LatencySummary floor_stats;
  if (!skip_floor) {
    progress("floor: ping-pong at " + std::to_string(floor.rate_hz) + " Hz for " +
             std::to_string(floor.seconds) + " s, domain " + std::to_string(floor.domain_id));
    const fs::path rtt_path = out / "floor_rtt.bin";
    fs::remove(rtt_path);
    flexarm::run::ProcessGroup group;
    auto spec = [&](const std::string& r, std::vector<std::string> extra) {
      flexarm::run::ProcessSpec s;
      s.name = r;
      s.argv = {self, "--role", r};
      const auto args = floorArgs(floor);
      s.argv.insert(s.argv.end(), args.begin(), args.end());
      s.argv.insert(s.argv.end(), extra.begin(), extra.end());
      s.log_file = (out / "logs" / ("floor_" + r + ".log")).string();
      return s;
    };
    group.start(spec("pong", {}), env);
    group.start(spec("ping", {"--rtt-file", rtt_path.string()}), env);
    const int code =
        waitFor(group, "ping", std::chrono::seconds(static_cast<int>(floor.seconds) + 60));
    group.stopAll(std::chrono::milliseconds(3000));
    std::vector<std::int64_t> rtt;
    if (std::ifstream in{rtt_path, std::ios::binary}) {
      in.seekg(0, std::ios::end);
      rtt.resize(static_cast<std::size_t>(in.tellg()) / sizeof(std::int64_t));
      in.seekg(0);
      in.read(reinterpret_cast<char*>(rtt.data()),
              static_cast<std::streamsize>(rtt.size() * sizeof(std::int64_t)));
    }
    if (code != 0 || rtt.empty()) {
      progress("floor failed (ping status " + std::to_string(code) + "), see " +
               (out / "logs").string());
      ok = false;
    }
    floor_stats = flexarm::bench::summarize(rtt);
    result["floor"] = toJson(floor_stats);
    result["floor_lost"] = floor_stats.lost;
    result["floor_variant"] = {{"transport", floor.transport},
                               {"data_sharing", floor.data_sharing},
                               {"reliability", floor.reliability},
                               {"wake", floor.wake},
                               {"loans", floor.loans}};
  }

  if (!skip_loop) {
    progress("loop: " + std::to_string(trials) + " trials of " + std::to_string(trial_seconds) +
             " s at " + std::to_string(floor.rate_hz) + " Hz, domain " +
             std::to_string(floor.domain_id));
    const fs::path log_path = out / "latency.csv";
    const fs::path db = out / "run.db";
    fs::remove(log_path);
    fs::remove(db);
    const std::vector<std::string> common = {
        "--config", cfg_path.string(), "--domain", std::to_string(floor.domain_id),
        "--profile", floor.profile_file, "--participant-profile", floor.participant_profile};
    auto spec = [&](const std::string& name, std::vector<std::string> extra) {
      flexarm::run::ProcessSpec s;
      s.name = name;
      s.argv = {bin_dir + "/flexarm-" + name};
      s.argv.insert(s.argv.end(), common.begin(), common.end());
      s.argv.insert(s.argv.end(), extra.begin(), extra.end());
      s.log_file = (out / "logs" / (name + ".log")).string();
      return s;
    };
    const std::string prio = std::to_string(floor.rt_priority);
    flexarm::run::ProcessGroup group;
    int code = -1;
    try {
      group.start(spec("recorder", {"--db", db.string()}), env);
      group.start(spec("learner", {}), env);
      group.start(spec("estimator", {}), env);
      group.start(spec("controller", {"--rt-priority", prio, "--answer", answer}), env);
      group.start(spec("plant", {"--clock", "realtime", "--budget", std::to_string(budget),
                                 "--rt-priority", prio, "--latency-log", log_path.string(),
                                 // the bench counts misses and runs of them; it aborts nothing
                                 "--max-missed-in-row", "0"}),
                  env);
      group.start(spec("supervisor", {"--iterations", std::to_string(trials - 1)}), env);
      code = waitFor(group, "supervisor",
                     std::chrono::seconds(static_cast<int>(trials * (trial_seconds + 20)) + 60));
    } catch (const std::exception& e) {
      progress(e.what());
    }
    // The services finish by themselves on EXPERIMENT_DONE.
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (group.runningCount() > 0 && std::chrono::steady_clock::now() < until) {
      group.poll();
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    group.stopAll(std::chrono::milliseconds(3000));
    if (code != 0) {
      progress("loop failed (supervisor status " + std::to_string(code) + "), see " +
               (out / "logs").string());
      ok = false;
    }
    try {
      const flexarm::bench::LoopLog log = flexarm::bench::readLatencyLog(log_path.string());
      const flexarm::bench::LatencySummary loop_stats = flexarm::bench::summarize(log.latency_ns);
      result["loop"] = toJson(loop_stats);
      result["misses"] = log.misses;
      result["commanded"] = log.commanded;
      result["miss_fraction"] =
          log.commanded ? static_cast<double>(log.misses) / static_cast<double>(log.commanded)
                        : 0.0;
      result["longest_miss_run"] = log.longest_miss_run;
      result["trials"] = log.trials;
      result["plant_wake_max_us"] = static_cast<double>(log.wake_max_ns) * 1e-3;
      if (!skip_floor && floor_stats.p99_us > 0.0)
        result["ratio_p99"] = loop_stats.p99_us / floor_stats.p99_us;
    } catch (const std::exception& e) {
      progress(e.what());
      ok = false;
    }
  }
  result["load_average_end"] = loadAverage();
  std::cout << result.dump() << std::endl;
  return ok ? 0 : 1;
}
