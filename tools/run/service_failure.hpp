#pragma once
// What flexarm-run says about a service that cannot go on (how it ended, the last error line
// of its log), and --service-args (extra arguments for one service's command line).
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "run/process_group.hpp"

namespace flexarm::run {

/// "exit status 2", or "signal 9 (SIGKILL)" when a signal ended it.
std::string describeExit(const Exit& e);

/// The last error line of a service's log (OUT/logs/<service>.log), trimmed: the last line
/// that is an spdlog line at level error or critical ("HH:MM:SS.mmm name[pid] error ...") or
/// that begins with one of `failure_prefixes` (the supervisor prints "giving up: ..."); when
/// there is none, the last non-blank line, CLI11's hint "Run with --help ..." aside (a bad
/// command line is printed on the line above it). Reads from byte `from` on (where this run's
/// part of a log begins; the whole file when it is shorter). "" when there is no such line or
/// the file cannot be read.
std::string lastErrorLine(const std::filesystem::path& log,
                          const std::vector<std::string>& failure_prefixes = {},
                          std::uintmax_t from = 0);

/// One --service-args SERVICE=ARGS: arguments appended to SERVICE's command line.
struct ServiceArgs {
  std::string service;
  std::vector<std::string> args;
};

/// Parses SERVICE=ARGS; ARGS is split at blanks (no quoting). Throws std::invalid_argument
/// naming the text when it has no '=', SERVICE is not one of `services`, or ARGS is blank.
ServiceArgs parseServiceArgs(const std::string& text, const std::vector<std::string>& services);

}  // namespace flexarm::run
