#include "node/service_options.hpp"

#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <fastdds/dds/log/Log.hpp>

#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <exception>
#include <map>
#include <thread>

#include "protocol/plant_ids.hpp"

namespace flexarm::node {
namespace {

std::atomic<bool> g_stop{false};

extern "C" void onSignal(int) { g_stop.store(true); }

thread_local std::string t_rig_tag;  // rigTag()

// %* of the log pattern: the thread's rigTag().
class RigTagFlag final : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg&, const std::tm&,
              spdlog::memory_buf_t& dest) override {
    dest.append(t_rig_tag.data(), t_rig_tag.data() + t_rig_tag.size());
  }
  std::unique_ptr<custom_flag_formatter> clone() const override {
    return std::make_unique<RigTagFlag>();
  }
};

std::string envOr(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return (v && *v) ? std::string(v) : fallback;
}

}  // namespace

bool stopRequested() noexcept { return g_stop.load(std::memory_order_relaxed); }
void requestStop() noexcept { g_stop.store(true); }

void deliverBeforeExit(const dds::DdsParticipant& participant,
                       std::chrono::milliseconds timeout) noexcept {
  if (participant.wait_for_acknowledgments(timeout)) return;
  try {
    spdlog::warn("not every reader acknowledged what this service wrote within {} ms (a reader "
                 "of a process that died stays matched until its lease ends)",
                 timeout.count());
  } catch (...) {
  }
}

dds::DdsOptions ServiceOptions::ddsOptions() const {
  dds::DdsOptions o;
  o.domain_id = domain_id;
  o.profile_file = profile_file;
  o.participant_profile = participant_profile;
  o.name = "flexarm-" + service + "-" + (rigs.empty() ? std::to_string(plant_id) : rigs);
  dds::apply_deployment_environment(o);  // FLEXARM_INTERFACE, FLEXARM_DISCOVERY_SERVER
  o.security_dir = security_dir;
  o.security_identity = service;
  o.participant_id = participant_id;
  o.shared_memory = !udp_only;
  o.partitions = partitions;
  o.share = rig_count > 1;
  // 2 MiB of shared-memory segment per plant it writes for, 4 MiB (the profile's) to 64 MiB:
  // 32 rigs' commands, estimates and records in one 4 MiB segment wrapped while they were
  // still unread (seen: "segment_size may be insufficient", the samples lost).
  if (rig_count > 2)
    o.shm_segment_size = static_cast<std::uint32_t>(std::min<std::size_t>(rig_count, 32) << 21);
  return o;
}

void addCommonOptions(CLI::App& app, ServiceOptions& opts) {
  opts.config_path = FLEXARM_SOURCE_DIR "/deploy/config/paper.yaml";
  opts.domain_id = std::atoi(envOr("FLEXARM_DOMAIN", "0").c_str());
  opts.profile_file = envOr("FASTRTPS_DEFAULT_PROFILES_FILE",
                            FLEXARM_SOURCE_DIR "/deploy/profiles/flexarm.xml");
  opts.participant_profile = envOr("FLEXARM_PARTICIPANT_PROFILE", "flexarm_participant");
  app.add_option("--config", opts.config_path, "experiment YAML")->capture_default_str();
  app.add_option("--domain", opts.domain_id, "DDS domain id")
      ->check(CLI::Range(0, 232))
      ->capture_default_str();
  app.add_option("--profile", opts.profile_file, "Fast DDS XML profiles file")
      ->capture_default_str();
  app.add_option("--participant-profile", opts.participant_profile,
                 "participant profile in the XML file")
      ->capture_default_str();
  app.add_option("--plant-id", opts.plant_id, "which plant this process serves")
      ->capture_default_str();
  opts.security_dir = envOr("FLEXARM_SECURITY_DIR", "");
  app.add_option("--security-dir", opts.security_dir,
                 "DDS Security directory of tools/lab secure-init (empty: not secured)");
  app.add_option("--participant-id", opts.participant_id,
                 "RTPS participant id (-1: the lowest one no live process holds and no killed "
                 "one left a shared-memory port for)")
      ->check(CLI::Range(-1, 119))
      ->capture_default_str();
  app.add_flag("--udp-only", opts.udp_only,
               "receive over UDPv4 only, without the profile's shared memory (the recorder of "
               "many rigs: docs/deployment.md)");
  app.add_option("--partition", opts.partitions,
                 "DDS partition of this service's readers and writers (repeatable; a rig of a "
                 "lab: plant-P, the learner and the recorder: plant-*; default: none)");
  app.add_option("--log-level", opts.log_level, "trace, debug, info, warn, error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}))
      ->capture_default_str();
}

int runService(int argc, char** argv, const std::string& service,
               const std::function<void(CLI::App&)>& extra,
               const std::function<int(const ServiceOptions&)>& body) {
  ServiceOptions opts;
  opts.service = service;
  CLI::App app{"flexarm-" + service};
  addCommonOptions(app, opts);
  if (extra) extra(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  auto logger = spdlog::stderr_color_mt(service);
  spdlog::set_default_logger(logger);
  auto formatter = std::make_unique<spdlog::pattern_formatter>();
  formatter->add_flag<RigTagFlag>('*').set_pattern("%H:%M:%S.%e %n[%P] %^%l%$ %*%v");
  spdlog::set_formatter(std::move(formatter));
  spdlog::set_level(spdlog::level::from_str(opts.log_level));
  // Fast DDS's own log (errors only by default) says more at debug and trace, or with
  // FLEXARM_DDS_LOG=warning: its warnings (a shared-memory port found unhealthy, a port
  // overflow, a refused sample) go to stdout.
  if (opts.log_level == "debug" || opts.log_level == "trace" ||
      envOr("FLEXARM_DDS_LOG", "") == "warning")
    eprosima::fastdds::dds::Log::SetVerbosity(eprosima::fastdds::dds::Log::Warning);
  try {
    opts.config = loadExperimentConfig(opts.config_path);
  } catch (const ConfigError& e) {
    spdlog::error("{}", e.what());
    return 2;
  }
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  try {
    return body(opts);
  } catch (const std::exception& e) {
    spdlog::critical("{} failed: {}", service, e.what());
    return 1;
  }
}

const std::string& rigTag() noexcept { return t_rig_tag; }

int runRigService(int argc, char** argv, const std::string& service,
                  const std::function<void(CLI::App&)>& extra,
                  const std::function<int(const ServiceOptions&)>& body) {
  std::string plant_ids;
  std::vector<std::string> plant_configs;
  bool rig_partitions = false;
  const auto options = [&](CLI::App& app) {
    app.add_option("--plant-ids", plant_ids,
                   "serve these plants, e.g. 0-7 or 0,2,5: one node per plant, each in a "
                   "thread, on one DDS participant (default: --plant-id)");
    app.add_option("--plant-config", plant_configs,
                   "P=FILE: plant P's experiment YAML (repeatable; default: --config)");
    app.add_flag("--rig-partitions", rig_partitions,
                 "plant P's node reads and writes in DDS partition plant-P (a lab of rigs)");
    if (extra) extra(app);
  };
  return runService(argc, argv, service, options, [&](const ServiceOptions& given) {
    std::vector<std::uint32_t> ids{given.plant_id};
    std::map<std::uint32_t, std::string> config_of;
    try {
      if (!plant_ids.empty()) ids = protocol::parsePlantIds(plant_ids);
      for (const std::string& text : plant_configs) {
        const auto [plant, path] = protocol::parsePlantConfig(text);
        if (std::find(ids.begin(), ids.end(), plant) == ids.end())
          throw std::invalid_argument("--plant-config " + text + ": plant " +
                                      std::to_string(plant) + " is not one of --plant-ids");
        config_of[plant] = path;
      }
    } catch (const std::invalid_argument& e) {
      spdlog::error("{}", e.what());
      return 2;
    }
    std::vector<ServiceOptions> rigs;
    for (const std::uint32_t id : ids) {
      ServiceOptions o = given;
      o.plant_id = id;
      if (const auto it = config_of.find(id); it != config_of.end()) {
        o.config_path = it->second;
        try {
          o.config = loadExperimentConfig(o.config_path);
        } catch (const ConfigError& e) {
          spdlog::error("plant {}: {}", id, e.what());
          return 2;
        }
      }
      if (rig_partitions) o.partitions.push_back("plant-" + std::to_string(id));
      if (ids.size() > 1) {
        o.rigs = plant_ids;
        o.rig_count = ids.size();
      }
      rigs.push_back(std::move(o));
    }
    if (rigs.size() == 1) return body(rigs.front());
    spdlog::info("serving plants {} in one process", protocol::formatIndices(ids));
    std::vector<int> codes(rigs.size(), 0);
    std::vector<std::thread> threads;
    for (std::size_t i = 0; i < rigs.size(); ++i) {
      threads.emplace_back([&, i] {
        t_rig_tag = "[plant " + std::to_string(rigs[i].plant_id) + "] ";
        try {
          codes[i] = body(rigs[i]);
        } catch (const std::exception& e) {
          spdlog::critical("{} failed: {}", service, e.what());
          codes[i] = 1;
        }
        if (codes[i] != 0 && !stopRequested()) requestStop();  // the others too
      });
    }
    for (std::thread& t : threads) t.join();
    return *std::max_element(codes.begin(), codes.end());
  });
}

}  // namespace flexarm::node
