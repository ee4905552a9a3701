#include "run/packet_capture.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

extern char** environ;

namespace flexarm::run {
namespace fs = std::filesystem;

namespace {

std::string readAll(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The last non-empty line of `text` without tshark's "Running as user root" warning.
std::string lastLine(const std::string& text) {
  std::istringstream in(text);
  std::string line, last;
  while (std::getline(in, line)) {
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    if (line.rfind("Running as user", 0) == 0) continue;
    last = line;
  }
  return last;
}

long countOf(const std::string& text, const char* what) {
  std::smatch m;
  if (std::regex_search(text, m, std::regex(std::string("(\\d+) packets? ") + what)))
    return std::stol(m[1].str());
  return -1;
}

}  // namespace

PortRange rtpsPorts(int domain) {
  constexpr int kPortBase = 7400, kDomainGain = 250, kMaxDomain = 232;
  if (domain < 0 || domain > kMaxDomain)
    throw std::invalid_argument("domain " + std::to_string(domain) + " is outside 0 .. " +
                                std::to_string(kMaxDomain));
  const int first = kPortBase + kDomainGain * domain;
  return {first, std::min(first + kDomainGain - 1, 65535)};
}

std::string captureFilter(int domain) {
  const PortRange r = rtpsPorts(domain);
  return "udp portrange " + std::to_string(r.first) + "-" + std::to_string(r.last);
}

PacketCapture::PacketCapture(fs::path file, int domain, fs::path log,
                             std::chrono::milliseconds ready_timeout)
    : file_(std::move(file)), log_(std::move(log)) {
  std::error_code ec;
  fs::remove(file_, ec);
  fs::remove(log_, ec);
  std::vector<std::string> args = {"tshark", "-i",          "lo", "-f", captureFilter(domain),
                                   "-w",     file_.string()};
  std::vector<char*> argv;
  for (auto& s : args) argv.push_back(s.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log_.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attr, 0);
  const int rc = posix_spawnp(&pid_, "tshark", &actions, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) {
    pid_ = -1;
    throw std::runtime_error(std::string("cannot start tshark: ") + std::strerror(rc) +
                             " (Debian package tshark)");
  }
  const auto deadline = std::chrono::steady_clock::now() + ready_timeout;
  while (true) {
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      const std::string said = lastLine(readAll(log_));
      throw std::runtime_error("tshark cannot capture on lo (exit status " +
                               std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) +
                               "): " + (said.empty() ? "it said nothing" : said) + " [log " +
                               log_.string() + "]");
    }
    if (readAll(log_).find("Capturing on") != std::string::npos && fs::exists(file_, ec)) return;
    if (std::chrono::steady_clock::now() > deadline) {
      stop(std::chrono::milliseconds(2000));
      throw std::runtime_error("tshark did not start capturing on lo within " +
                               std::to_string(ready_timeout.count()) + " ms [log " + log_.string() +
                               "]");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

PacketCapture::~PacketCapture() { stop(); }

CaptureSummary PacketCapture::stop(std::chrono::milliseconds grace) {
  if (pid_ < 0) return summary_;
  kill(pid_, SIGINT);
  const auto deadline = std::chrono::steady_clock::now() + grace;
  int status = 0;
  bool ended = false;
  while (std::chrono::steady_clock::now() < deadline) {
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      ended = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (!ended) {
    kill(-pid_, SIGKILL);  // tshark and its dumpcap
    waitpid(pid_, &status, 0);
  }
  pid_ = -1;
  const std::string said = readAll(log_);
  summary_.finished = ended;
  summary_.packets = countOf(said, "captured");
  summary_.dropped = std::max(0L, countOf(said, "dropped"));
  std::error_code ec;
  summary_.bytes = fs::file_size(file_, ec);
  if (ec) summary_.bytes = 0;
  return summary_;
}

}  // namespace flexarm::run
