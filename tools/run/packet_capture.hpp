#pragma once
// PacketCapture: tshark on the loopback interface, writing one DDS domain's RTPS traffic to a
// pcapng file while a run goes on (flexarm-run --capture FILE, docs/capture.md). Only `lo`:
// the run's participants then use the UDP-only loopback profile, so every RTPS message of the
// run passes there.
#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>

namespace flexarm::run {

/// The UDP ports of DDS domain `domain` by the RTPS well-known port mapping (PB 7400, DG 250,
/// PG 2, d0 0, d1 10, d2 1, d3 11): 7400 + 250 * domain up to the next domain's first port,
/// which holds the multicast and unicast ports of participant ids 0 .. 119. `last` is at most
/// 65535. Throws std::invalid_argument naming the domain when it is outside 0 .. 232.
struct PortRange {
  int first = 0;
  int last = 0;
};
PortRange rtpsPorts(int domain);

/// The capture filter (BPF) of domain `domain`: "udp portrange FIRST-LAST".
std::string captureFilter(int domain);

/// What tshark said when it ended.
struct CaptureSummary {
  bool finished = false;     ///< it ended on SIGINT by itself (the file is complete)
  long packets = -1;         ///< "N packets captured" (-1 when it did not say)
  long dropped = 0;          ///< "N packets dropped" (by the kernel or the capture)
  std::uintmax_t bytes = 0;  ///< size of the file
};

class PacketCapture {
 public:
  /// Starts `tshark -i lo -f captureFilter(domain) -w file` in a process group of its own
  /// (a Ctrl-C on the terminal does not end it before the services), its output to `log`,
  /// and returns once it captures: it said "Capturing on" and the file exists. Throws
  /// std::runtime_error with tshark's last line when it exits first (for instance no
  /// permission to capture on lo) or does not capture within `ready_timeout`.
  PacketCapture(std::filesystem::path file, int domain, std::filesystem::path log,
                std::chrono::milliseconds ready_timeout = std::chrono::seconds(20));
  PacketCapture(const PacketCapture&) = delete;
  PacketCapture& operator=(const PacketCapture&) = delete;
  /// stop() when it still runs.
  ~PacketCapture();

  /// SIGINT, then waits up to `grace` for tshark to close the file (SIGKILL after that: the
  /// file may then lack its last block). Once only; later calls return the same summary.
  CaptureSummary stop(std::chrono::milliseconds grace = std::chrono::seconds(10));

  const std::filesystem::path& file() const noexcept { return file_; }

 private:
  std::filesystem::path file_;
  std::filesystem::path log_;
  pid_t pid_ = -1;
  CaptureSummary summary_;
};

}  // namespace flexarm::run
