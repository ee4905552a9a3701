#include "run/process_group.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace flexarm::run {
namespace {

Exit exitOf(const std::string& name, int status) {
  if (WIFEXITED(status)) return {name, WEXITSTATUS(status), 0};
  if (WIFSIGNALED(status)) return {name, 128 + WTERMSIG(status), WTERMSIG(status)};
  return {name, -1, 0};
}

}  // namespace

ProcessGroup::~ProcessGroup() { stopAll(std::chrono::milliseconds(2000)); }

void ProcessGroup::start(const ProcessSpec& spec, const std::vector<std::string>& env) {
  std::vector<std::string> envs;
  for (char** e = environ; *e; ++e) envs.emplace_back(*e);
  envs.insert(envs.end(), env.begin(), env.end());
  std::vector<char*> envp;
  for (auto& s : envs) envp.push_back(s.data());
  envp.push_back(nullptr);
  std::vector<std::string> args = spec.argv;
  std::vector<char*> argv;
  for (auto& s : args) argv.push_back(s.data());
  argv.push_back(nullptr);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (!spec.log_file.empty()) {
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, spec.log_file.c_str(),
                                     O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  }
  posix_spawn_file_actions_addclose(&actions, STDIN_FILENO);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw std::runtime_error("cannot start " + spec.argv[0] + ": " + std::strerror(rc));
  pids_[pid] = spec.name;
}

std::vector<Exit> ProcessGroup::poll() {
  std::vector<Exit> out;
  for (auto it = pids_.begin(); it != pids_.end();) {
    int status = 0;
    rusage ru{};
    const pid_t r = wait4(it->first, &status, WNOHANG, &ru);
    if (r == it->first) {
      out.push_back(exitOf(it->second, status));
      Usage& u = usage_[it->second];
      u.cpu_s += static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
                 1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
      u.max_rss_kb = std::max(u.max_rss_kb, ru.ru_maxrss);
      ++u.runs;
      it = pids_.erase(it);
    } else {
      ++it;
    }
  }
  return out;
}

bool ProcessGroup::running(const std::string& name) const {
  for (const auto& [pid, n] : pids_)
    if (n == name) return true;
  return false;
}

std::vector<Exit> ProcessGroup::stopAll(std::chrono::milliseconds grace,
                                        const std::set<std::string>& spare) {
  std::vector<Exit> out = poll();
  const auto stopping = [&] {
    for (const auto& [pid, name] : pids_)
      if (spare.count(name) == 0) return true;
    return false;
  };
  for (const auto& [pid, name] : pids_)
    if (spare.count(name) == 0) kill(pid, SIGTERM);
  const auto deadline = std::chrono::steady_clock::now() + grace;
  while (stopping() && std::chrono::steady_clock::now() < deadline) {
    for (auto& e : poll()) out.push_back(e);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  for (const auto& [pid, name] : pids_)
    if (spare.count(name) == 0) kill(pid, SIGKILL);
  while (stopping()) {
    for (auto& e : poll()) out.push_back(e);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return out;
}

}  // namespace flexarm::run
