#pragma once
// ProcessGroup: the service processes of one run, started with posix_spawn and stopped
// together (SIGTERM, then SIGKILL after a grace period). Not thread-safe.
#include <sys/types.h>

#include <chrono>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace flexarm::run {

struct ProcessSpec {
  std::string name;               ///< e.g. "plant"
  std::vector<std::string> argv;  ///< argv[0] is the executable path
  std::string log_file;           ///< stdout and stderr go here; empty: inherit ours
};

struct Exit {
  std::string name;
  int code = 0;    ///< exit status, or 128 + signal number
  int signal = 0;  ///< the signal that ended it; 0 when it exited (code is then its status)
};

/// What the processes of one name used, over all their runs (a restarted service runs again
/// under its name): from wait4's rusage of each exited process.
struct Usage {
  double cpu_s = 0.0;       ///< user + system CPU time, summed over the runs
  long max_rss_kb = 0;      ///< the largest peak resident set of one run
  int runs = 0;             ///< processes of this name that exited
};

class ProcessGroup {
 public:
  ProcessGroup() = default;
  ProcessGroup(const ProcessGroup&) = delete;
  ProcessGroup& operator=(const ProcessGroup&) = delete;
  /// Stops whatever still runs.
  ~ProcessGroup();

  /// Starts a process with `env` added to ours. Throws std::runtime_error naming the
  /// executable when it cannot be started.
  void start(const ProcessSpec& spec, const std::vector<std::string>& env);

  /// Reaps any exited child without blocking.
  std::vector<Exit> poll();

  bool running(const std::string& name) const;
  std::size_t runningCount() const { return pids_.size(); }

  /// SIGTERM to every running process not named in `spare`, SIGKILL to those still alive
  /// after `grace`; returns their exits (and those of any other child that exited meanwhile).
  std::vector<Exit> stopAll(std::chrono::milliseconds grace,
                            const std::set<std::string>& spare = {});

  /// Per process name, what its exited processes used (running ones are not in it yet).
  const std::map<std::string, Usage>& usage() const noexcept { return usage_; }

 private:
  std::map<pid_t, std::string> pids_;
  std::map<std::string, Usage> usage_;
};

}  // namespace flexarm::run
