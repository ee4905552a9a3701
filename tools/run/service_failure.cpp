#include "run/service_failure.hpp"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>

namespace flexarm::run {
namespace {

std::string trimmed(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return {};
  const auto last = s.find_last_not_of(" \t\r\n");
  return s.substr(first, last - first + 1);
}

bool startsWith(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

}  // namespace

std::string describeExit(const Exit& e) {
  if (e.signal > 0) {
    const char* abbrev = sigabbrev_np(e.signal);
    return "signal " + std::to_string(e.signal) +
           (abbrev ? " (SIG" + std::string(abbrev) + ")" : std::string());
  }
  return "exit status " + std::to_string(e.code);
}

std::string lastErrorLine(const std::filesystem::path& log,
                          const std::vector<std::string>& failure_prefixes, std::uintmax_t from) {
  std::ifstream in(log);
  std::error_code ec;
  if (from > 0 && from <= std::filesystem::file_size(log, ec) && !ec)
    in.seekg(static_cast<std::streamoff>(from));
  // node::runService's pattern "%H:%M:%S.%e %n[%P] %l %v".
  static const std::regex kErrorLine(R"(^\d\d:\d\d:\d\d\.\d{3} \S+\[\d+\] (error|critical) )");
  std::string last_error, last_line;
  for (std::string raw; std::getline(in, raw);) {
    const std::string line = trimmed(raw);
    if (line.empty()) continue;
    const bool failure = std::any_of(failure_prefixes.begin(), failure_prefixes.end(),
                                     [&](const std::string& p) { return startsWith(line, p); });
    if (failure || std::regex_search(line, kErrorLine)) last_error = line;
    if (!startsWith(line, "Run with --help")) last_line = line;
  }
  return last_error.empty() ? last_line : last_error;
}

ServiceArgs parseServiceArgs(const std::string& text, const std::vector<std::string>& services) {
  const auto eq = text.find('=');
  if (eq == std::string::npos)
    throw std::invalid_argument("--service-args '" + text + "': expected SERVICE=ARGS");
  ServiceArgs out;
  out.service = text.substr(0, eq);
  if (std::find(services.begin(), services.end(), out.service) == services.end()) {
    std::string known;
    for (const std::string& s : services) known += (known.empty() ? "" : ", ") + s;
    throw std::invalid_argument("--service-args '" + text + "': unknown service '" + out.service +
                                "' (one of " + known + ")");
  }
  std::istringstream words(text.substr(eq + 1));
  for (std::string w; words >> w;) out.args.push_back(w);
  if (out.args.empty())
    throw std::invalid_argument("--service-args '" + text + "': no arguments after '='");
  return out;
}

}  // namespace flexarm::run
