#include "dds/participant_id.hpp"

#include <fcntl.h>
#include <netinet/in.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <mutex>
#include <set>
#include <stdexcept>
#include <utility>

namespace flexarm::dds {
namespace {

// RTPS well-known ports (DDSI-RTPS 9.6.1.1): PB 7400, DG 250, PG 2, d1 10, d3 11.
int unicastPort(int domain_id, int id, int offset) {
  return 7400 + 250 * domain_id + offset + 2 * id;
}

bool udpPortFree(int port) {
  const int s = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (s < 0) return true;  // cannot tell; Fast DDS will find out
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_ANY);
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  const bool free = ::bind(s, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0;
  ::close(s);
  return free;
}

std::mutex given_up_mutex;
std::set<std::pair<int, int>> given_up;  // (domain, id) this process will not take again

bool wasGivenUp(int domain_id, int id) {
  std::lock_guard<std::mutex> lock(given_up_mutex);
  return given_up.count({domain_id, id}) != 0;
}

}  // namespace

void ParticipantIdLease::give_up() noexcept {
  try {
    std::lock_guard<std::mutex> lock(given_up_mutex);
    given_up.insert({domain_id_, id_});
  } catch (...) {
    // Out of memory: the id may be tried again, and its participant fail again.
  }
}

std::optional<ParticipantIdLease> ParticipantIdLease::acquire(int domain_id, int max_id,
                                                              const std::string& shm_dir) {
  if (domain_id < 0 || domain_id > 232)
    throw std::invalid_argument("ParticipantIdLease: domain id " + std::to_string(domain_id) +
                                " is outside 0 .. 232");
  if (max_id < 0 || max_id > 119)
    throw std::invalid_argument("ParticipantIdLease: max_id " + std::to_string(max_id) +
                                " is outside 0 .. 119");
  namespace fs = std::filesystem;
  for (int id = 0; id <= max_id; ++id) {
    if (wasGivenUp(domain_id, id)) continue;
    const std::string lock = shm_dir + "/flexarm_participant_" + std::to_string(domain_id) + "_" +
                             std::to_string(id);
    // Readable by every user of the host (an flock needs no write access), whatever the umask.
    int fd = ::open(lock.c_str(), O_RDONLY | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0) fd = ::open(lock.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) continue;
    (void)::fchmod(fd, 0666);  // fails, harmlessly, on another user's file
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {  // a live flexarm process holds this id
      ::close(fd);
      continue;
    }
    bool usable = true;
    for (int offset : {10, 11}) {
      const int port = unicastPort(domain_id, id, offset);
      std::error_code ec;
      if (fs::exists(shm_dir + "/fastrtps_port" + std::to_string(port) + "_el", ec) ||
          !udpPortFree(port))
        usable = false;
    }
    if (usable) return ParticipantIdLease(domain_id, id, fd);
    ::close(fd);  // releases the lock
  }
  return std::nullopt;
}

ParticipantIdLease::ParticipantIdLease(ParticipantIdLease&& other) noexcept
    : domain_id_(other.domain_id_), id_(other.id_), fd_(other.fd_) {
  other.fd_ = -1;
}

ParticipantIdLease& ParticipantIdLease::operator=(ParticipantIdLease&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    domain_id_ = other.domain_id_;
    id_ = other.id_;
    fd_ = other.fd_;
    other.fd_ = -1;
  }
  return *this;
}

ParticipantIdLease::~ParticipantIdLease() {
  if (fd_ >= 0) ::close(fd_);
}

}  // namespace flexarm::dds
