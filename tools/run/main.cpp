// flexarm-run: runs the full experiment as independent processes on a private DDS domain.
//
//   flexarm-run --bin-dir DIR --root DIR [--config FILE] [--realtime] [--iterations K]
//               [--out DIR] [--domain ID] [--timeout S] [--skip-identify] [--start-delay S]
//               [--max-restarts N] [--secure [--security-dir DIR]]
//               [--service-args SERVICE=ARGS ...] [--plants N] [--capture FILE.pcapng]
//               [--bridge [--bridge-port P]]
//
// Starts recorder and plant, then the identification (report §3): flexarm-identifier runs the
// identification trial (trial -1, a PRBS) on the plant, estimates Ja, k, b, f, ktau and writes
// OUT/identified_model.yaml, OUT/identification.json and OUT/identification.csv; the estimates
// are printed beside the simulator's true values, and OUT/config_identified.yaml is the config
// with model: the estimate and simulator.model: the true plant. Then learner, estimator,
// controller and supervisor start on that config, so the LQG and the ILC are designed on the
// identified model while the simulated rig stays what it was. --skip-identify designs on the
// config's model as given (no identification trial).
// Every service logs to OUT/logs/<name>.log; the supervisor's log (its progress) is also copied
// to stdout as it comes.
// A service that dies (a failure status or a signal) before the experiment is done is started
// again with the same arguments, at most --max-restarts times each (compose's restart policy):
// the learner resumes from OUT/learner_state, the others from the topics' durable state.
// summary.json counts them in `restarts` and lists them in `restart_log`.
// A run that cannot go on ends: when a service has used up its restarts, exits with status 2
// (a bad command line or config: it would fail the same way again, so it is not restarted),
// the identification fails, or the supervisor exits with a failure (it gave up a trial), the
// experiment is stopped at once: SIGTERM to every service but the recorder, SIGKILL to those
// left after 5 s, then the recorder (SIGTERM: it commits and checks run.db; SIGKILL only after
// 10 s). stderr gets one line naming the service, how it ended and the last error line of its
// log; summary.json its `failure` {service, exit, signal, reason, last_error, log} (null when
// none).
// When the supervisor finishes, the others are stopped, the trial table is printed and
// OUT/summary.json written (with an `identification` object: null when skipped).
// --service-args SERVICE=ARGS (repeatable) appends ARGS, split at blanks, to that service's
// command line, e.g. --service-args 'learner=--log-level debug' (diagnosis, tests); with
// several rigs, to that service of every rig.
// --plants N: a lab of N simulated rigs, plant ids 0 .. N-1, each with its own true plant
// (simulator.spread) and noise seed. Each rig has its own plant, identifier, estimator,
// controller and supervisor (processes plant, plant-1, ..., logs logs/plant-1.log, ...), is
// identified on its own (rig P > 0 writes its files to OUT/plants/P/) and designed on its own
// estimate; one learner (--plant-config per rig) and one recorder (--plant-ids) serve all.
// Each supervisor sequences its rig on its own. summary.json gets `plants` (one entry per
// rig); the printed trial tables are per rig up to 4 rigs, then one line per rig.
// --capture FILE: every participant on the UDP-only loopback profile
// (flexarm_participant_udp_loopback: no shared memory, no data-sharing) and tshark on `lo`,
// filtered to the domain's RTPS ports, writing FILE (pcapng); tshark is started before the
// services and stopped (SIGINT, so the file is complete) after the last one ended. The
// capture is in summary.json's `capture` (docs/capture.md).
// --bridge: flexarm-bridge runs beside the services from the start (the live view for Foxglove,
// Lichtblick or a browser, docs/bridge.md) on 127.0.0.1:--bridge-port (default 8765), reading
// every topic of the run's domain (with --secure as the subscribe-only identity monitor); the
// URL is printed, and the bridge is stopped with the others at the end. It only watches: when
// it cannot go on (its restarts used up, a bad command line, the port taken) the run goes on
// without it.
// Exit status: 0 when the identification (unless skipped) and every trial completed and were
// recorded; 3 when the run was stopped because a service could not go on (above); 2 for a bad
// config or command line; 130 when interrupted (SIGINT, SIGTERM, SIGHUP); 1 otherwise
// (--timeout ran out, the identification's results were not usable, trials missing from
// run.db).
#include <sys/wait.h>
#include <unistd.h>
#include <CLI/CLI.hpp>
#include <csignal>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <thread>

#include "cli/load_config.hpp"
#include "config/experiment_config.hpp"
#include "identifier/identification_report.hpp"
#include "model/rig_spread.hpp"
#include "run/log_relay.hpp"
#include "run/packet_capture.hpp"
#include "run/process_group.hpp"
#include "run/run_summary.hpp"
#include "run/service_failure.hpp"

namespace fs = std::filesystem;

namespace {

// Exit status of a run stopped because a service could not go on.
constexpr int kServiceFailed = 3;
// The services' status for a bad command line or config (node::runService): not restarted.
constexpr int kBadConfigStatus = 2;
// The services flexarm-run starts (names of --service-args and of OUT/logs/<name>.log).
const std::vector<std::string> kServices = {"recorder",  "plant",      "identifier", "learner",
                                            "estimator", "controller", "supervisor"};
// What --service-args also accepts: flexarm-bridge (--bridge), which only watches the run.
const std::vector<std::string> kServicesAndBridge = {"recorder",   "plant",      "identifier",
                                                     "learner",    "estimator",  "controller",
                                                     "supervisor", "bridge"};
// The process name of flexarm-bridge (--bridge).
const std::string kBridge = "bridge";
// How the supervisor says it failed (supervisor_core.cpp prints these, not at an spdlog level).
const std::vector<std::string> kSupervisorFailures = {"giving up: ", "services not up after "};
// Rigs of one run: at most the learner's and the recorder's 32 plants. With simple discovery
// the run's participants must also fit the 32 participant ids the loopback profile's
// discovery reaches (deploy/profiles; counted below, per --shared-roles).
constexpr int kMaxRigsWithServer = 32;
// The participant ids the loopback profile's simple discovery reaches.
constexpr int kSimpleDiscoveryParticipants = 32;
// The roles one process can serve every rig of (runRigService: --plant-ids).
const std::vector<std::string> kShareableRoles = {"plant", "estimator", "controller", "supervisor"};

bool discoveryServerClient(const std::string& participant_profile) {
  return participant_profile == "flexarm_discovery_client" ||
         participant_profile == "flexarm_discovery_super_client";
}

// The process name of `role` for rig `rig`: "plant" for rig 0, "plant-1" for rig 1, ...
std::string rigName(const std::string& role, int rig) {
  return rig <= 0 ? role : role + "-" + std::to_string(rig);
}

// The supervisor's wait for the services to be up (and for each trial to be ready) [s]:
// its default 30 s, or 2 s per rig for a lab of more than 15 rigs.
int readyTimeoutFor(int plants) { return std::max(30, 2 * plants); }

// "plant-1" -> "plant"; a name without a rig suffix is its own role.
std::string roleOf(const std::string& name) {
  const std::size_t dash = name.rfind('-');
  if (dash == std::string::npos || dash + 1 == name.size() ||
      name.find_first_not_of("0123456789", dash + 1) != std::string::npos)
    return name;
  return name.substr(0, dash);
}

// The rig of a process name ("plant-3" -> 3, "plant" -> 0).
int rigOf(const std::string& name) {
  const std::string role = roleOf(name);
  return role.size() == name.size() ? 0 : std::stoi(name.substr(role.size() + 1));
}

std::atomic<bool> g_interrupted{false};
extern "C" void onSignal(int) { g_interrupted.store(true); }

std::string timestamp() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", std::localtime(&t));
  return buf;
}

std::string readText(const fs::path& p) {
  std::ifstream in(p);
  if (!in) throw std::runtime_error("cannot read " + p.string());
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// The estimate of identification.json with Jm and r from `fixed`.
flexarm::FlexibleJointParams estimateOf(const nlohmann::json& j,
                                        const flexarm::FlexibleJointParams& fixed) {
  flexarm::FlexibleJointParams p = fixed;
  p.Ja = j.at("Ja").get<double>();
  p.k = j.at("k").get<double>();
  p.b = j.at("b").get<double>();
  p.f = j.at("f").get<double>();
  p.ktau = j.at("ktau").get<double>();
  p.validate();
  return p;
}

// {Ja, k, b, f, ktau, Jm, r}
nlohmann::json modelJson(const flexarm::FlexibleJointParams& p) {
  return {{"Ja", p.Ja},     {"k", p.k},   {"b", p.b}, {"f", p.f},
          {"ktau", p.ktau}, {"Jm", p.Jm}, {"r", p.r}};
}

// The estimates beside the simulator's true values; adds `true` and `error_percent` to `j`.
// `label`: "identification" or "identification of plant 2".
void printIdentification(nlohmann::json& j, const flexarm::FlexibleJointParams& truth,
                         double wall_s, const std::string& label) {
  std::printf(
      "%s: %s, focus %s, %s s of data at T = %s s; estimated in %.2f s "
      "(%.1f s with the experiment)\n",
      label.c_str(), j["experiment"]["mode"].get<std::string>().c_str(),
      j["focus"].get<std::string>().c_str(), j["experiment"]["duration"].dump().c_str(),
      j["sample_time"].dump().c_str(), j["elapsed_s"].get<double>(), wall_s);
  std::printf("  %-6s %12s %12s %12s %12s %9s\n", "", "start", "estimate", "std", "true", "error");
  const std::pair<const char*, double> rows[] = {
      {"Ja", truth.Ja}, {"k", truth.k}, {"b", truth.b}, {"f", truth.f}, {"ktau", truth.ktau}};
  for (const auto& [name, t] : rows) {
    const double est = j[name].get<double>();
    const double err = 100.0 * (est / t - 1.0);
    j["true"][name] = t;
    j["error_percent"][name] = err;
    std::printf("  %-6s %12.6g %12.6g %12.2g %12.6g %+8.2f%%\n", name,
                j["initial"][name].get<double>(), est, j["std"][name].get<double>(), t, err);
  }
  std::printf("  validation fit %.2f %%; residuals %s, %s with the input\n",
              j["fit_percent"].get<double>(),
              j["whiteness"]["passed"].get<bool>() ? "white" : "not white",
              j["cross_correlation"]["passed"].get<bool>() ? "uncorrelated" : "correlated");
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"flexarm-run: the simulated ILC experiment, one process per service"};
  std::string bin_dir, root, config_path, out_dir, profile, participant_profile;
  bool realtime = false;
  int iterations = -1;
  int domain = -1;
  double timeout_s = 600.0;
  bool skip_identify = false;
  double start_delay = 0.0;
  int max_restarts = 5;
  int plants = 1;
  std::string shared_roles_text = "estimator,controller,supervisor";
  app.add_option("--bin-dir", bin_dir, "where the service binaries are")->required();
  app.add_option("--root", root, "source tree (default config, profiles, results/)")->required();
  app.add_option("--config", config_path, "experiment YAML (default deploy/config/paper.yaml)");
  app.add_flag("--realtime", realtime, "plant on a periodic timer at T instead of lockstep");
  app.add_option("--iterations", iterations, "learning trials (default ilc.iterations)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--out", out_dir, "results folder (default results/<timestamp>)");
  app.add_option("--domain", domain, "DDS domain id (default: derived from the process id)")
      ->check(CLI::Range(0, 232));
  app.add_option("--profile", profile,
                 "Fast DDS XML profiles (default deploy/profiles/flexarm.xml)");
  app.add_option("--participant-profile", participant_profile,
                 "participant profile (default flexarm_participant_loopback: this host only)");
  app.add_option("--timeout", timeout_s, "give up after this many seconds")->capture_default_str();
  app.add_flag("--skip-identify", skip_identify,
               "no identification: design on the config's model as given");
  app.add_option("--start-delay", start_delay,
                 "seconds from all services up to trial 0 (lets a monitor started with the run "
                 "finish discovery)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--max-restarts", max_restarts,
                 "restarts of each service that dies before the experiment is done (0: none; "
                 "the supervisor is never restarted)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--plants", plants,
                 "simulated rigs, plant ids 0 .. N-1, each its own plant (simulator.spread), "
                 "identification and design; one learner and one recorder for all")
      ->check(CLI::Range(1, kMaxRigsWithServer))
      ->capture_default_str();
  app.add_option("--shared-roles", shared_roles_text,
                 "with --plants N > 1: these roles (of plant, estimator, controller, "
                 "supervisor; 'none': none) run as one process serving every rig, one node "
                 "per rig on one participant; the others as one process per rig "
                 "(docs/many-rigs.md)")
      ->capture_default_str();
  bool secure = false;
  std::string security_dir;
  app.add_flag("--secure", secure,
               "DDS Security: PKI-DH authentication, access control, AES-GCM encryption");
  app.add_option("--security-dir", security_dir,
                 "with --secure: tools/lab secure-init's directory (default <bin-dir>/../security, "
                 "created when missing)");
  std::string capture_file;
  app.add_option("--capture", capture_file,
                 "capture the run's RTPS traffic on lo with tshark into this pcapng file "
                 "(every service on UDP over 127.0.0.1; docs/capture.md)");
  bool bridge = false;
  int bridge_port = 8765;
  app.add_flag("--bridge", bridge,
               "start flexarm-bridge beside the services: every topic live over the Foxglove "
               "WebSocket protocol and HTTP on 127.0.0.1:--bridge-port (docs/bridge.md)");
  app.add_option("--bridge-port", bridge_port, "with --bridge: its TCP port")
      ->check(CLI::Range(1, 65535))
      ->capture_default_str();
  std::string log_level;
  app.add_option("--log-level", log_level,
                 "log level of every service (default: the services' own, info); debug also "
                 "logs DDS discovery")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));
  std::vector<std::string> service_args_text;
  app.add_option("--service-args", service_args_text,
                 "SERVICE=ARGS: append ARGS (split at blanks) to that service's command line, "
                 "e.g. 'learner=--log-level debug' (repeatable; for diagnosis and tests)")
      ->allow_extra_args(false);
  app.footer(
      "Exit status: 0 every trial completed and was recorded; 3 stopped because a service could "
      "not go on (restarts used up, status 2, the identification failed, the supervisor gave "
      "up); 2 bad config or command line; 130 interrupted; 1 otherwise (timeout, trials "
      "missing).");
  CLI11_PARSE(app, argc, argv);
  std::map<std::string, std::vector<std::string>> service_args;
  for (const std::string& text : service_args_text) {
    try {
      const flexarm::run::ServiceArgs a = flexarm::run::parseServiceArgs(text, kServicesAndBridge);
      auto& list = service_args[a.service];
      list.insert(list.end(), a.args.begin(), a.args.end());
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "flexarm-run: %s\n", e.what());
      return 2;
    }
  }
  if (secure) {
    // secure-init creates the directory when it is missing and refuses (status 3) one made
    // for fewer topics than this version has; the default one is then made anew.
    const bool default_dir = security_dir.empty();
    if (default_dir) security_dir = bin_dir + "/../security";
    security_dir = fs::weakly_canonical(fs::absolute(security_dir)).string();
    const std::string init =
        "'" + root + "/tools/security/secure_init.sh' --dir '" + security_dir + "' >/dev/null";
    int status = std::system(init.c_str());
    if (default_dir && WIFEXITED(status) && WEXITSTATUS(status) == 3) {
      std::printf("flexarm-run: %s is of an older version: creating it anew\n",
                  security_dir.c_str());
      status = std::system((init + " --force").c_str());
    }
    if (status != 0) {
      std::fprintf(stderr, "flexarm-run: %s failed\n", init.c_str());
      return 1;
    }
  }

  if (config_path.empty()) config_path = root + "/deploy/config/paper.yaml";
  if (profile.empty()) profile = root + "/deploy/profiles/flexarm.xml";
  // A capture on lo sees the run only when every message is a datagram on 127.0.0.1.
  constexpr const char* kCaptureProfile = "flexarm_participant_udp_loopback";
  if (!capture_file.empty()) {
    if (!participant_profile.empty() && participant_profile != kCaptureProfile) {
      std::fprintf(stderr,
                   "flexarm-run: --capture with --participant-profile %s: a capture on lo needs "
                   "the participant profile %s (UDP on 127.0.0.1 only; leave "
                   "--participant-profile out)\n",
                   participant_profile.c_str(), kCaptureProfile);
      return 2;
    }
    if (fs::is_directory(capture_file)) {
      std::fprintf(stderr, "flexarm-run: --capture %s is a directory, not a file\n",
                   capture_file.c_str());
      return 2;
    }
    participant_profile = kCaptureProfile;
  }
  if (participant_profile.empty()) participant_profile = "flexarm_participant_loopback";
  std::set<std::string> shared_roles;
  if (shared_roles_text != "none") {
    std::size_t begin = 0;
    while (begin <= shared_roles_text.size()) {
      const std::size_t end =
          std::min(shared_roles_text.find(',', begin), shared_roles_text.size());
      const std::string role = shared_roles_text.substr(begin, end - begin);
      if (std::find(kShareableRoles.begin(), kShareableRoles.end(), role) ==
          kShareableRoles.end()) {
        std::fprintf(stderr,
                     "flexarm-run: --shared-roles '%s': '%s' is not one of plant, estimator, "
                     "controller, supervisor (or 'none')\n",
                     shared_roles_text.c_str(), role.c_str());
        return 2;
      }
      shared_roles.insert(role);
      begin = end + 1;
    }
  }
  if (plants == 1) shared_roles.clear();
  const auto shared = [&](const std::string& role) { return shared_roles.count(role) != 0; };
  // Participants alive at once: during the identification the plants, an identifier per rig
  // and the recorder; then the plants, estimators, controllers, supervisors (one process each
  // per rig, or one for all of a shared role), the learner and the recorder.
  const auto processes = [&](const std::string& role) { return shared(role) ? 1 : plants; };
  const int learning_participants = processes("plant") + processes("estimator") +
                                    processes("controller") + processes("supervisor") + 2 +
                                    (bridge ? 1 : 0);
  const int participants =
      skip_identify ? learning_participants
                    : std::max(learning_participants,
                               processes("plant") + plants + 1 + (bridge ? 1 : 0));
  if (participants > kSimpleDiscoveryParticipants && !discoveryServerClient(participant_profile)) {
    std::fprintf(stderr,
                 "flexarm-run: --plants %d: with simple discovery (participant profile %s) %d "
                 "participants do not fit the %d participant ids the loopback discovery "
                 "reaches; more rigs need a discovery server (--participant-profile "
                 "flexarm_discovery_client, FLEXARM_DISCOVERY_SERVER) or more --shared-roles "
                 "(docs/many-rigs.md)\n",
                 plants, participant_profile.c_str(), participants, kSimpleDiscoveryParticipants);
    return 2;
  }
  flexarm::ExperimentConfig cfg;
  if (!flexarm::cli::loadConfigOrReport(config_path, cfg)) return 2;
  if (!skip_identify) {
    try {
      (void)cfg.identificationSamples();
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr,
                   "%s: %s (set identification.duration in the config, or run with "
                   "--skip-identify)\n",
                   config_path.c_str(), e.what());
      return 2;
    }
  }
  const int K = iterations >= 0 ? iterations : cfg.ilc.iterations;
  if (domain < 0) domain = 20 + static_cast<int>(getpid() % 200);
  if (out_dir.empty()) out_dir = root + "/results/" + timestamp();
  const fs::path out = fs::absolute(out_dir);
  fs::create_directories(out / "logs");
  fs::copy_file(config_path, out / "config.yaml", fs::copy_options::overwrite_existing);
  const fs::path db = out / "run.db";
  fs::remove(db);
  // The recorder's MCAP files of an earlier run into this folder (run.mcap, run.1.mcap, ...):
  // this run's recorder writes run.mcap, and run.1.mcap, ... only when it is restarted.
  for (const fs::directory_entry& e : fs::directory_iterator(out)) {
    const std::string name = e.path().filename().string();
    if (e.is_regular_file() && name.rfind("run.", 0) == 0 && e.path().extension() == ".mcap")
      fs::remove(e.path());
  }

  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  std::signal(SIGHUP, onSignal);  // a closed terminal stops the run as Ctrl-C does

  // tshark first: it captures before the first service announces itself.
  std::optional<flexarm::run::PacketCapture> capture;
  if (!capture_file.empty()) {
    const fs::path file = fs::absolute(capture_file);
    try {
      if (file.has_parent_path()) fs::create_directories(file.parent_path());
      capture.emplace(file, domain, out / "logs" / "tshark.log");
    } catch (const std::exception& e) {
      std::fprintf(stderr, "flexarm-run: --capture %s: %s\n", capture_file.c_str(), e.what());
      return 1;
    }
    std::printf("flexarm-run: capturing %s on lo into %s\n",
                flexarm::run::captureFilter(domain).c_str(), file.c_str());
    std::fflush(stdout);
  }

  auto commonFor = [&](const fs::path& cfg_file) {
    std::vector<std::string> args{"--config",
                                  fs::absolute(cfg_file).string(),
                                  "--domain",
                                  std::to_string(domain),
                                  "--profile",
                                  fs::absolute(profile).string(),
                                  "--participant-profile",
                                  participant_profile};
    if (secure) args.insert(args.end(), {"--security-dir", security_dir});
    if (!log_level.empty()) args.insert(args.end(), {"--log-level", log_level});
    return args;
  };
  const auto logOf = [&](const std::string& name) { return out / "logs" / (name + ".log"); };
  // The process of `role` for rig `rig` (with --plant-id when the run has several rigs), or,
  // rig < 0, the one process that serves every rig: the learner, the recorder, and a shared
  // role (--shared-roles: --plant-ids, --rig-partitions, each rig's design config).
  const std::string all_plants = "0-" + std::to_string(plants - 1);
  auto spec = [&](const std::string& role, int rig, const fs::path& cfg_file,
                  std::vector<std::string> extra) {
    flexarm::run::ProcessSpec s;
    s.name = rigName(role, rig);
    s.argv = {bin_dir + "/flexarm-" + role};
    const std::vector<std::string> common = commonFor(cfg_file);
    s.argv.insert(s.argv.end(), common.begin(), common.end());
    if (plants > 1 && rig >= 0) s.argv.insert(s.argv.end(), {"--plant-id", std::to_string(rig)});
    // Several rigs: a DDS partition per rig, so that a rig's loop samples reach its own
    // controller and estimator only; the learner and the recorder serve every rig's. A shared
    // role puts each rig's node in that rig's partition.
    if (plants > 1 && rig < 0 && shared(role))
      s.argv.insert(s.argv.end(), {"--plant-ids", all_plants, "--rig-partitions"});
    else if (plants > 1)
      s.argv.insert(s.argv.end(),
                    {"--partition", rig >= 0 ? "plant-" + std::to_string(rig) : "plant-*"});
    s.argv.insert(s.argv.end(), extra.begin(), extra.end());
    if (const auto it = service_args.find(role); it != service_args.end())
      s.argv.insert(s.argv.end(), it->second.begin(), it->second.end());
    s.log_file = logOf(s.name).string();
    return s;
  };
  // Where rig P's own files go: OUT for rig 0 (as in a run of one rig), OUT/plants/P else.
  const auto rigDir = [&](int rig) {
    const fs::path d = rig == 0 ? out : out / "plants" / std::to_string(rig);
    fs::create_directories(d);
    return d;
  };

  std::printf("flexarm-run: %s%s%d learning trials, %s clock, domain %d, results in %s\n",
              plants > 1 ? (std::to_string(plants) + " rigs, ").c_str() : "",
              skip_identify ? "" : "identification, then ", K, realtime ? "realtime" : "lockstep",
              domain, out.c_str());
  std::fflush(stdout);
  const auto t0 = std::chrono::steady_clock::now();
  const auto timedOut = [&] {
    return std::chrono::steady_clock::now() - t0 > std::chrono::duration<double>(timeout_s);
  };
  flexarm::run::ProcessGroup group;
  // Restarts, as compose's restart policy would do them: a service (not the supervisor, not
  // the identifier) that exits with a failure or a signal is started again with the same
  // arguments, at most max_restarts times each; each restart is logged and counted.
  std::map<std::string, flexarm::run::ProcessSpec> specs;
  std::map<std::string, int> restarts_of;
  // Where this run's part of each log begins (a reused --out appends to the old logs).
  std::map<std::string, std::uintmax_t> log_start;
  nlohmann::json restart_log = nlohmann::json::array();
  int restarts = 0;
  const std::vector<std::string> env = {"FASTRTPS_DEFAULT_PROFILES_FILE=" +
                                        fs::absolute(profile).string()};
  auto launch = [&](const flexarm::run::ProcessSpec& s) {
    specs[s.name] = s;
    std::error_code ec;
    const std::uintmax_t size = fs::file_size(logOf(s.name), ec);
    log_start.emplace(s.name, ec ? 0 : size);
    group.start(s, env);
  };
  const auto secondsSinceStart = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  // The first service that could not go on; the experiment is then stopped.
  struct Failure {
    flexarm::run::Exit exit;
    std::string reason;
    std::string last_error;
    double at_s = 0.0;
  };
  std::optional<Failure> failure;
  auto fail = [&](const flexarm::run::Exit& e, const std::string& reason) {
    if (failure) return;
    const std::vector<std::string> prefixes =
        roleOf(e.name) == "supervisor" ? kSupervisorFailures : std::vector<std::string>{};
    failure =
        Failure{e, reason, flexarm::run::lastErrorLine(logOf(e.name), prefixes, log_start[e.name]),
                secondsSinceStart()};
    std::fprintf(stderr,
                 "flexarm-run: %s cannot go on (%s; %s) at %.2f s; its last error: %s [log %s]; "
                 "stopping the experiment\n",
                 e.name.c_str(), flexarm::run::describeExit(e).c_str(), reason.c_str(),
                 failure->at_s,
                 failure->last_error.empty() ? "(its log is empty)" : failure->last_error.c_str(),
                 logOf(e.name).c_str());
    std::fflush(stderr);
  };
  // Handles an exit of a service other than the supervisors and the identifiers; false when
  // it cannot go on (then `failure` says why).
  auto onExit = [&](const flexarm::run::Exit& e) {
    const double at = secondsSinceStart();
    if (e.code == 0 && e.signal == 0) return true;  // finished (EXPERIMENT_DONE)
    if (e.name == kBridge) {
      // It only watches: restarted while it has restarts left, else the run goes on without it.
      std::fprintf(stderr, "flexarm-run: bridge exited with status %d at %.2f s (see %s)\n",
                   e.code, at, logOf(e.name).c_str());
      const bool bad_config = e.signal == 0 && e.code == kBadConfigStatus;
      if (failure || bad_config || restarts_of[e.name] >= max_restarts) {
        std::fprintf(stderr, "flexarm-run: the bridge cannot go on (%s); the run goes on without "
                     "it\n", bad_config ? "a bad command line" : "restarts used up");
        return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      try {
        group.start(specs.at(e.name), env);
      } catch (const std::exception& ex) {
        std::fprintf(stderr, "flexarm-run: restarting the bridge failed: %s\n", ex.what());
        return true;
      }
      ++restarts_of[e.name];
      restart_log.push_back({{"service", e.name}, {"exit_status", e.code}, {"at_s", at}});
      return true;
    }
    std::fprintf(stderr, "flexarm-run: %s exited with status %d at %.2f s (see %s)\n",
                 e.name.c_str(), e.code, at, logOf(e.name).c_str());
    if (failure) return false;  // the experiment is being stopped: nothing is restarted
    const auto spec_it = specs.find(e.name);
    if (spec_it == specs.end()) {
      fail(e, "not started by this run");
      return false;
    }
    if (e.signal == 0 && e.code == kBadConfigStatus) {
      fail(e, "a bad command line or config: not restarted, it would fail again");
      return false;
    }
    if (restarts_of[e.name] >= max_restarts) {
      fail(e, max_restarts == 0 ? std::string("no restarts (--max-restarts 0)")
                                : "restarts used up (" + std::to_string(restarts_of[e.name]) +
                                      " of " + std::to_string(max_restarts) + ")");
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    // A fresh RTPS participant id, not the killed process's, whose shared-memory port is stale
    // (participant.hpp): 31, 30, ... (the loopback profile reaches ids up to 31), from the top
    // of the range, while services started without one lease ids from the bottom.
    flexarm::run::ProcessSpec again = spec_it->second;
    // At most 12, and only the ids above those of the run's participants.
    const int free_ids = std::max(0, std::min(12, kSimpleDiscoveryParticipants - participants));
    if (restarts < free_ids) {
      again.argv.push_back("--participant-id");
      again.argv.push_back(std::to_string(31 - restarts));
    }
    try {
      group.start(again, env);
    } catch (const std::exception& ex) {
      fail(e, std::string("restarting it failed: ") + ex.what());
      return false;
    }
    ++restarts;
    const int n = ++restarts_of[e.name];
    std::printf("flexarm-run: restarted %s (restart %d of at most %d) after exit status %d\n",
                e.name.c_str(), n, max_restarts, e.code);
    std::fflush(stdout);
    restart_log.push_back({{"service", e.name}, {"exit_status", e.code}, {"at_s", at}});
    return true;
  };
  // Per rig: the learning services' config (the identified one, or the config as given), the
  // true plant of the simulated rig and what its identification gave.
  struct Rig {
    fs::path design_config;
    flexarm::FlexibleJointParams truth;
    nlohmann::json identification;  // null when skipped
    bool identified = false;
    std::optional<flexarm::run::Exit> identifier_exit;
  };
  std::vector<Rig> rigs(static_cast<std::size_t>(plants));
  for (int p = 0; p < plants; ++p) {
    Rig& rig = rigs[static_cast<std::size_t>(p)];
    rig.design_config = config_path;
    rig.identified = skip_identify;
    rig.truth = flexarm::rigSettings(cfg.simulator, static_cast<std::uint32_t>(p)).plant;
  }
  const auto allIdentified = [&] {
    for (const Rig& r : rigs)
      if (!r.identified) return false;
    return true;
  };
  try {
    // K bounds the trials the recorder stores (-1 .. K). The recorder receives over UDP only:
    // it reads every writer of the host and may fall behind, and a shared-memory listener of
    // Fast DDS 2.9 that still holds a message of a process that has exited stops at it for
    // good (docs/deployment.md).
    std::vector<std::string> recorder_args{"--db", db.string(), "--iterations", std::to_string(K),
                                           "--udp-only"};
    if (plants > 1)
      recorder_args.insert(recorder_args.end(), {"--plant-ids", "0-" + std::to_string(plants - 1)});
    launch(spec("recorder", -1, config_path, recorder_args));
    if (bridge) {
      // Over UDP only, as the recorder: it reads every writer of the host (see above).
      launch(spec(kBridge, -1, config_path,
                  {"--port", std::to_string(bridge_port), "--udp-only", "--iterations",
                   std::to_string(K)}));
      std::printf("flexarm-run: bridge on ws://127.0.0.1:%d (Foxglove WebSocket) and "
                  "http://127.0.0.1:%d/ [log %s]\n",
                  bridge_port, bridge_port, logOf(kBridge).c_str());
      // The page (services/bridge/web) learns K and the reference it draws e_k against from
      // the bridge's serverInfo metadata (--iterations K, the config's reference).
      std::printf("flexarm-run: live page http://127.0.0.1:%d/\n", bridge_port);
      std::fflush(stdout);
    }
    if (shared("plant"))
      launch(spec("plant", -1, config_path, {"--clock", realtime ? "realtime" : "lockstep"}));
    else
      for (int p = 0; p < plants; ++p)
        launch(spec("plant", p, config_path, {"--clock", realtime ? "realtime" : "lockstep"}));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "flexarm-run: %s\n", e.what());
    return 1;
  }

  int supervisor_code = -1;
  if (!skip_identify) {
    try {
      for (int p = 0; p < plants; ++p) {
        const fs::path dir = rigDir(p);
        launch(spec("identifier", p, config_path,
                    {"--model-out", (dir / "identified_model.yaml").string(), "--json-out",
                     (dir / "identification.json").string(), "--csv-out",
                     (dir / "identification.csv").string()}));
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "flexarm-run: %s\n", e.what());
      return 1;
    }
    const auto identifiersDone = [&] {
      for (const Rig& r : rigs)
        if (!r.identifier_exit) return false;
      return true;
    };
    while (!identifiersDone() && !failure && !g_interrupted.load() && !timedOut()) {
      for (const auto& e : group.poll()) {
        if (g_interrupted.load()) break;
        if (roleOf(e.name) == "identifier") {
          Rig& rig = rigs[static_cast<std::size_t>(rigOf(e.name))];
          rig.identifier_exit = e;
          if ((e.code != 0 || e.signal != 0) && !g_interrupted.load())
            fail(e, "the identification failed (it is not repeated)");
        } else if (e.code == 0 && e.signal == 0 && e.name != kBridge) {
          fail(e, "it ended before the learning trials");
        } else {
          onExit(e);
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    const double wall = secondsSinceStart();
    for (int p = 0; p < plants && !failure && !g_interrupted.load(); ++p) {
      Rig& rig = rigs[static_cast<std::size_t>(p)];
      if (!rig.identifier_exit) continue;
      const fs::path dir = rigDir(p);
      try {
        rig.identification = nlohmann::json::parse(readText(dir / "identification.json"));
        const flexarm::FlexibleJointParams estimate = estimateOf(rig.identification, cfg.model);
        printIdentification(rig.identification, rig.truth, wall,
                            plants > 1 ? "identification of plant " + std::to_string(p)
                                       : std::string("identification"));
        const fs::path identified_config = dir / "config_identified.yaml";
        std::ofstream(identified_config) << flexarm::identifier::identifiedConfigYaml(
            readText(config_path), estimate, rig.truth);
        (void)flexarm::loadExperimentConfig(identified_config.string());
        rig.design_config = identified_config;
        rig.identification["model_file"] = (dir / "identified_model.yaml").string();
        rig.identification["config"] = identified_config.string();
        rig.identification["wall_s"] = wall;
        rig.identified = true;
      } catch (const std::exception& e) {
        std::fprintf(stderr, "flexarm-run: the identification%s's results are not usable: %s\n",
                     plants > 1 ? (" of plant " + std::to_string(p)).c_str() : "", e.what());
      }
    }
    if (!identifiersDone() && !failure && !g_interrupted.load()) {
      std::fprintf(stderr, "flexarm-run: no identification after %.0f s, stopping\n", timeout_s);
    }
    if (!allIdentified()) supervisor_code = 1;  // nothing to learn on: stop below
  }

  // Each supervisor's output goes to its log, and from there to our stdout as it comes (with
  // the plant before each line when there are several).
  std::vector<std::unique_ptr<flexarm::run::LogRelay>> supervisor_output;
  std::map<std::string, int> supervisor_codes;  // by process name, once it ended
  // CLOCK_MONOTONIC (steady_clock) when the learning services were started, as the recorder
  // stamps what it receives: the time to discovery is measured against it.
  std::int64_t learning_started_ns = 0;
  if (allIdentified() && !failure && !g_interrupted.load()) {
    try {
      // The learner keeps (k, U_k) in OUT/learner_state: restarted, it resumes from there.
      std::vector<std::string> learner_args{"--state-dir", (out / "learner_state").string()};
      if (plants > 1) {
        learner_args.insert(learner_args.end(), {"--plant-ids", "0-" + std::to_string(plants - 1)});
        for (int p = 1; p < plants; ++p) {
          learner_args.insert(learner_args.end(),
                              {"--plant-config", std::to_string(p) + "=" +
                                                     fs::absolute(rigs[p].design_config).string()});
        }
      }
      learning_started_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                std::chrono::steady_clock::now().time_since_epoch())
                                .count();
      launch(spec("learner", -1, rigs[0].design_config, learner_args));
      // A shared role's process gets each rig's design config (rig 0's is its --config).
      std::vector<std::string> rig_configs;
      for (int p = 1; p < plants; ++p)
        rig_configs.insert(rig_configs.end(),
                           {"--plant-config", std::to_string(p) + "=" +
                                                  fs::absolute(rigs[p].design_config).string()});
      const auto withRigConfigs = [&](std::vector<std::string> args) {
        args.insert(args.end(), rig_configs.begin(), rig_configs.end());
        return args;
      };
      // Realtime: the loop's two processes run SCHED_FIFO (the plant by default, the
      // controller when asked); refused, they warn and go on.
      const std::vector<std::string> controller_args =
          realtime ? std::vector<std::string>{"--rt-priority", "80"} : std::vector<std::string>{};
      // Discovery grows with the rigs (about 13 s at 32 rigs through the discovery server,
      // docs/many-rigs.md): the wait for the services to be up is 30 s, or 2 s per rig.
      const std::vector<std::string> supervisor_args{
          "--iterations",    std::to_string(K),
          "--start-delay",   std::to_string(start_delay),
          "--ready-timeout", std::to_string(readyTimeoutFor(plants))};
      if (shared("estimator"))
        launch(spec("estimator", -1, rigs[0].design_config, withRigConfigs({})));
      if (shared("controller"))
        launch(spec("controller", -1, rigs[0].design_config, withRigConfigs(controller_args)));
      for (int p = 0; p < plants; ++p) {
        const fs::path& design = rigs[static_cast<std::size_t>(p)].design_config;
        if (!shared("estimator")) launch(spec("estimator", p, design, {}));
        if (!shared("controller")) launch(spec("controller", p, design, controller_args));
      }
      // A shared supervisor tags each rig's lines itself ("[plant P] ", node::rigTag()).
      const int supervisors = shared("supervisor") ? 1 : plants;
      for (int p = 0; p < supervisors; ++p) {
        const int rig = shared("supervisor") ? -1 : p;
        const std::string name = rigName("supervisor", rig);
        supervisor_output.push_back(std::make_unique<flexarm::run::LogRelay>(
            logOf(name), stdout, std::chrono::milliseconds(10),
            plants > 1 && rig >= 0 ? "[plant " + std::to_string(p) + "] " : std::string()));
        launch(spec("supervisor", rig, rigs[static_cast<std::size_t>(p)].design_config,
                    rig < 0 ? withRigConfigs(supervisor_args) : supervisor_args));
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "flexarm-run: %s\n", e.what());
      return 1;
    }
  }

  while (supervisor_code < 0 && !failure && !g_interrupted.load()) {
    for (const auto& e : group.poll()) {
      if (g_interrupted.load()) break;
      if (roleOf(e.name) == "supervisor") {
        supervisor_codes[e.name] = e.code;
        if (e.code != 0 || e.signal != 0) {
          // its last lines first
          supervisor_output[static_cast<std::size_t>(rigOf(e.name))]->stop();
          fail(e, e.signal == 0 && e.code == 1 ? "the experiment failed: it gave up"
                                               : "it ended before the experiment was done");
        }
      } else {
        onExit(e);
      }
    }
    if (static_cast<int>(supervisor_codes.size()) == (shared("supervisor") ? 1 : plants)) {
      supervisor_code = 0;
      for (const auto& [name, code] : supervisor_codes) supervisor_code |= code;
    }
    if (timedOut()) {
      std::fprintf(stderr, "flexarm-run: no result after %.0f s, stopping\n", timeout_s);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  // The services finish by themselves on EXPERIMENT_DONE; the recorder flushes first. (After
  // a failure or a failed identification: stop them at once.)
  const bool identified = allIdentified();
  const bool finished = identified && supervisor_code == 0 && !failure;
  const auto wait_until =
      std::chrono::steady_clock::now() + std::chrono::seconds(finished ? 10 : 0);
  // (The bridge does not finish by itself: it is stopped below with the others.)
  const auto running = [&] { return group.runningCount() - (group.running(kBridge) ? 1 : 0); };
  while (running() > 0 && std::chrono::steady_clock::now() < wait_until &&
         !g_interrupted.load()) {
    (void)group.poll();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  // Every service but the recorder first (each waits up to 3 s for its readers to acknowledge
  // what it wrote), then the recorder, which commits what it holds and checks run.db.
  const auto stopped = [](const std::vector<flexarm::run::Exit>& exits) {
    for (const auto& e : exits)
      std::fprintf(stderr, "flexarm-run: stopped %s (status %d)\n", e.name.c_str(), e.code);
  };
  stopped(group.stopAll(std::chrono::milliseconds(5000), {"recorder"}));
  stopped(group.stopAll(std::chrono::milliseconds(10000)));
  for (auto& relay : supervisor_output) relay->stop();
  nlohmann::json capture_json = nullptr;
  if (capture) {
    const flexarm::run::CaptureSummary c = capture->stop();
    std::printf("flexarm-run: capture %s: %ld packets, %ju bytes%s%s\n", capture->file().c_str(),
                c.packets, c.bytes,
                c.dropped > 0 ? (", " + std::to_string(c.dropped) + " dropped").c_str() : "",
                c.finished ? "" : " (tshark did not finish: the file may be incomplete)");
    capture_json = {{"file", capture->file().string()},
                    {"filter", flexarm::run::captureFilter(domain)},
                    {"packets", c.packets},
                    {"dropped", c.dropped},
                    {"bytes", c.bytes},
                    {"complete", c.finished}};
  }
  const double elapsed = secondsSinceStart();
  if (g_interrupted.load()) {
    std::fprintf(stderr, "flexarm-run: interrupted; partial results in %s\n", out.c_str());
  }

  const bool ran = identified && supervisor_code == 0 && !failure && !g_interrupted.load();
  std::vector<flexarm::run::RigSummary> rig_summaries;
  for (int p = 0; p < plants; ++p) {
    flexarm::run::RigSummary r;
    r.plant_id = static_cast<unsigned>(p);
    try {
      r.run = flexarm::run::readRunSummary(db.string(), r.plant_id);
    } catch (const std::exception& e) {
      if (p == 0) std::fprintf(stderr, "flexarm-run: cannot read %s: %s\n", db.c_str(), e.what());
    }
    r.run.iterations = K;
    // K + 1 learning trials, and K adjoint trials when the law runs them (model_free).
    r.run.completed = ran && static_cast<int>(r.run.trials.size()) == K + 1 &&
                      static_cast<int>(r.run.adjoint_trials.size()) ==
                          (flexarm::hasAdjointTrials(cfg.ilc.law) ? K : 0);
    const Rig& rig = rigs[static_cast<std::size_t>(p)];
    r.true_model = modelJson(rig.truth);
    r.identified_model = rig.identification.is_object()
                             ? modelJson(estimateOf(rig.identification, cfg.model))
                             : nlohmann::json();
    for (const auto& [name, n] : restarts_of)
      if (roleOf(name) != "learner" && roleOf(name) != "recorder" && name != kBridge &&
          !shared(roleOf(name)) &&
          rigOf(name) == p)
        r.restarts += n;
    rig_summaries.push_back(std::move(r));
  }
  flexarm::run::RunSummary summary = rig_summaries.front().run;
  summary.iterations = K;
  summary.clock = realtime ? "realtime" : "lockstep";
  summary.domain_id = domain;
  summary.restarts = restarts;
  summary.elapsed_s = elapsed;
  summary.config = fs::absolute(config_path).string();
  summary.completed = true;
  for (const flexarm::run::RigSummary& r : rig_summaries)
    summary.completed = summary.completed && r.run.completed;
  if (plants == 1 || plants <= 4) {
    for (const flexarm::run::RigSummary& r : rig_summaries) {
      if (plants > 1) std::printf("\nplant %u\n", r.plant_id);
      std::printf("%s%s", plants > 1 ? "" : "\n", flexarm::run::formatTrialTable(r.run).c_str());
    }
  }
  if (plants > 1) std::printf("\n%s", flexarm::run::formatRigTable(rig_summaries).c_str());
  nlohmann::json summary_json = flexarm::run::toJson(summary);
  nlohmann::json identification = rigs[0].identification;
  if (identification.is_object()) {  // in identification.json
    identification.erase("bode");
    identification.erase("validation");
  }
  summary_json["identification"] = identification;
  summary_json["restart_log"] = restart_log;
  summary_json["capture"] = capture_json;
  if (plants > 1) {
    summary_json["plants"] = nlohmann::json::array();
    for (const flexarm::run::RigSummary& r : rig_summaries)
      summary_json["plants"].push_back(flexarm::run::toJson(r));
  }
  // What the run cost: time to discovery, participants, CPU and memory per process.
  summary_json["discovery_s"] = nullptr;
  if (learning_started_ns > 0) {
    std::int64_t last = 0;
    for (const flexarm::run::RigSummary& r : rig_summaries)
      last = r.run.first_reset_ns > 0 && last >= 0 ? std::max(last, r.run.first_reset_ns) : -1;
    if (last > learning_started_ns)
      summary_json["discovery_s"] = 1e-9 * static_cast<double>(last - learning_started_ns);
  }
  summary_json["participants"] = specs.size();
  summary_json["processes"] = nlohmann::json::array();
  for (const auto& [name, u] : group.usage())
    summary_json["processes"].push_back(
        {{"name", name},
         {"runs", u.runs},
         {"cpu_s", u.cpu_s},
         {"max_rss_mb", static_cast<double>(u.max_rss_kb) / 1024.0}});
  summary_json["failure"] = nullptr;
  if (failure) {
    const int sig = failure->exit.signal;
    const char* abbrev = sig > 0 ? sigabbrev_np(sig) : nullptr;
    summary_json["failure"] = {
        {"service", failure->exit.name},
        {"exit", failure->exit.code},
        {"signal", abbrev ? nlohmann::json("SIG" + std::string(abbrev)) : nlohmann::json()},
        {"reason", failure->reason},
        {"last_error", failure->last_error},
        {"log", logOf(failure->exit.name).string()},
        {"at_s", failure->at_s}};
  }
  std::ofstream(out / "summary.json") << summary_json.dump(2) << "\n";
  std::fflush(stderr);
  std::printf("\n%s in %.1f s%s; database %s, summary %s\n",
              summary.completed ? "completed" : "NOT completed", elapsed,
              failure ? (" (stopped: " + failure->exit.name + " could not go on, " +
                         flexarm::run::describeExit(failure->exit) + ")")
                            .c_str()
                      : "",
              db.c_str(), (out / "summary.json").c_str());
  if (g_interrupted.load()) return 130;
  if (failure) return kServiceFailed;
  return summary.completed ? 0 : 1;
}
