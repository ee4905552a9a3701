#pragma once
// What every service process is told on its command line, and the one way to start it.
//
//   flexarm-<name> --config FILE [--domain ID] [--profile XML] [--participant-profile NAME]
//                  [--plant-id ID] [--log-level LEVEL] [--udp-only] [--partition NAME ...]
//
// Defaults: --config deploy/config/paper.yaml of the source tree; --domain from FLEXARM_DOMAIN
// (else 0); --profile from FASTRTPS_DEFAULT_PROFILES_FILE (else deploy/profiles/flexarm.xml);
// --participant-profile from FLEXARM_PARTICIPANT_PROFILE (else flexarm_participant).
// Deployment settings from the environment (dds::apply_deployment_environment):
// FLEXARM_INTERFACE (UDPv4 interface whitelist), FLEXARM_DISCOVERY_SERVER (discovery servers of
// a discovery-client profile).
// DDS Security: --security-dir DIR (default FLEXARM_SECURITY_DIR; empty: not secured) is the
// directory of tools/lab secure-init; the service authenticates as its own identity there.
#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "config/experiment_config.hpp"
#include "dds/participant.hpp"

namespace flexarm::node {

struct ServiceOptions {
  std::string service;  ///< e.g. "plant"
  std::string config_path;
  int domain_id = 0;
  std::string profile_file;
  std::string participant_profile = "flexarm_participant";
  std::uint32_t plant_id = 0;
  std::string log_level = "info";
  std::string security_dir;  ///< tools/lab secure-init's directory; empty: not secured
  int participant_id = -1;   ///< RTPS participant id; < 0: the first free one
  bool udp_only = false;     ///< --udp-only: no shared memory (dds::DdsOptions::shared_memory)
  std::vector<std::string> partitions;  ///< --partition NAME ... (dds::DdsOptions::partitions)
  /// Plants this process serves (runRigService): with more than one, its participant is
  /// shared by their nodes (dds::DdsOptions::share) and its shared-memory segment grows with
  /// them (dds::DdsOptions::shm_segment_size); `rigs` names them all.
  std::size_t rig_count = 1;
  std::string rigs;  ///< e.g. "0-7": the plants of this process (participant name), or empty
  ExperimentConfig config;  ///< loaded from config_path

  dds::DdsOptions ddsOptions() const;
};

/// Set by SIGINT/SIGTERM (installed by runService). Loops poll it.
bool stopRequested() noexcept;
/// Asks the loops to stop (as a signal would).
void requestStop() noexcept;

/// How long a service waits at its end for what it wrote to be acknowledged.
inline constexpr std::chrono::milliseconds kDeliverTimeout{3000};

/// Waits until every matched reliable reader has acknowledged everything `participant` wrote,
/// or `timeout` has passed; logs a warning when some reader did not. Every service that
/// writes records or trial control calls it once its loop has ended: a sample lost on the
/// wire is re-sent only while its writer still exists. Never throws.
void deliverBeforeExit(const dds::DdsParticipant& participant,
                       std::chrono::milliseconds timeout = kDeliverTimeout) noexcept;

/// Adds the common options to `app` (service-specific ones may be added before parsing).
void addCommonOptions(CLI::App& app, ServiceOptions& opts);

/// The body of every service's main():
///   parse options (CLI errors: exit 2), load the config (ConfigError: message, exit 2),
///   set up logging, route SIGINT/SIGTERM to stop, run `body` (returns the exit code),
///   catch any exception once (logged, exit 1).
/// `extra` may add service-specific options to the CLI app before parsing.
int runService(int argc, char** argv, const std::string& service,
               const std::function<void(CLI::App&)>& extra,
               const std::function<int(const ServiceOptions&)>& body);

/// runService for a service that can serve several rigs in one process (plant, estimator,
/// controller, supervisor). Adds
///   --plant-ids LIST       serve these plants (e.g. 0-7): one node per plant, each in a thread
///                          of its own, all on one DDS participant (default: --plant-id alone)
///   --plant-config P=FILE  plant P's experiment config (repeatable; default: --config)
///   --rig-partitions       plant P's node reads and writes in DDS partition "plant-P" (a lab
///                          of rigs, docs/many-rigs.md), besides any --partition
/// and runs `body` once per plant with that plant's plant_id, config and partitions. With
/// several plants, each plant's log lines begin with "[plant P] " (rigTag()), a body that
/// throws is logged and asks the other plants to stop (exit 1), and the exit code is the
/// largest of the plants'. A bad --plant-ids or --plant-config, or a config that does not
/// load: exit 2 naming it.
int runRigService(int argc, char** argv, const std::string& service,
                  const std::function<void(CLI::App&)>& extra,
                  const std::function<int(const ServiceOptions&)>& body);

/// "[plant P] " in a thread of a runRigService process that serves several plants; else "".
const std::string& rigTag() noexcept;

}  // namespace flexarm::node
