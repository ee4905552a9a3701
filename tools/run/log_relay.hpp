#pragma once
// LogRelay: copies what a growing file gains to a stream, as it comes. flexarm-run writes the
// supervisor's output to OUT/logs/supervisor.log (so that its last error line can be read back)
// and shows it on its own stdout through one of these.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>

namespace flexarm::run {

class LogRelay {
 public:
  /// Follows `file` from its current end (from its start when it does not exist yet: it may
  /// be created later), polling every `period` on a thread of its own (first after one
  /// period); copies whole lines to `to`, each after `prefix` (e.g. "[rig 2] " when several
  /// supervisors share a terminal), and flushes it.
  LogRelay(std::filesystem::path file, std::FILE* to,
           std::chrono::milliseconds period = std::chrono::milliseconds(10),
           std::string prefix = "");
  LogRelay(const LogRelay&) = delete;
  LogRelay& operator=(const LogRelay&) = delete;
  /// stop().
  ~LogRelay();

  /// Copies the whole lines appended since the last copy (with `partial`, also an unfinished
  /// last line); returns the bytes copied. Never throws.
  std::size_t pump(bool partial = false) noexcept;

  /// Ends the thread, then copies whatever is left, an unfinished last line included.
  void stop() noexcept;

 private:
  std::filesystem::path file_;
  std::FILE* to_;
  std::chrono::milliseconds period_;
  std::string prefix_;
  bool line_start_ = true;  ///< the next byte copied begins a line (gets the prefix)
  std::mutex mutex_;        ///< the copy (pump)
  std::uintmax_t offset_ = 0;
  std::mutex stop_mutex_;
  std::condition_variable stop_cv_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace flexarm::run
