#pragma once
// The floor of the loop benchmark: a bare Fast DDS ping-pong between two processes, with the
// loop's message types (SensorSample out, ActuatorCommand back) and, by default, the loop's QoS
// profiles (loop_writer / loop_reader of deploy/profiles/flexarm.xml) on the loop's participant
// profile. The ping side publishes on absolute deadlines at the loop's rate and stamps each
// reply as it is taken; the pong side answers each sample as it is taken. Nothing else runs in
// either process, so the round trip is what Fast DDS itself costs on this host.
//
// The variants measured for README's table change one thing each: the transport (UDPv4 only,
// i.e. without the shared-memory transport and data-sharing), data-sharing off, best-effort
// writers, zero-copy loans (loan_sample / take with loans), and waking an application thread
// through a WaitSet instead of answering in the listener.
//
// This is a benchmark tool: it talks to Fast DDS directly (the services only do so through
// services/dds), so that nothing of the project's own wrappers is in the floor.
#include <cstdint>
#include <string>
#include <vector>

namespace flexarm::bench {

struct PingPongOptions {
  int domain_id = 0;
  std::string profile_file;  ///< XML profiles (deploy/profiles/flexarm.xml)
  std::string participant_profile = "flexarm_participant_loopback";
  std::string writer_profile = "loop_writer";
  std::string reader_profile = "loop_reader";
  std::string transport = "default";  ///< default (the profile's) | udp (drop SHM, no data-sharing)
  std::string data_sharing = "profile";  ///< profile | off
  std::string reliability = "profile";   ///< profile | best_effort (writers and readers)
  std::string wake = "listener";         ///< listener | waitset
  bool loans = false;                    ///< loan_sample on write, take with loans
  double rate_hz = 1000.0;
  double seconds = 60.0;
  int warmup = 200;      ///< pings sent before the measurement, not counted
  int rt_priority = 80;  ///< SCHED_FIFO of the process (0: default policy)

  /// Throws std::invalid_argument naming the option when a value is not one of those above,
  /// rate_hz or seconds is not finite and > 0, or rate_hz x seconds exceeds 10^8 pings.
  void validate() const;
};

/// The ping side: waits (up to 20 s) for the pong, sends warmup + rate x seconds pings, and
/// returns the round trip of each counted ping in ns (-1: no reply within 1 s of the last
/// ping). Tells the pong to exit at the end. Throws std::runtime_error when an entity cannot
/// be created or no pong is matched.
std::vector<std::int64_t> runPing(const PingPongOptions& options);

/// The pong side: answers until the ping says it is done, or SIGTERM/SIGINT, or `idle_s`
/// seconds without a ping once one has come. Returns the number of replies. Throws
/// std::runtime_error when an entity cannot be created.
std::uint64_t runPong(const PingPongOptions& options, double idle_s = 30.0);

}  // namespace flexarm::bench
