#pragma once
// ParticipantIdLease: an RTPS participant id that this process holds while it lives, chosen so
// that a restarted service never takes over the shared-memory port of a killed one.
//
// Fast DDS 2.9 picks the first id whose UDP port is free. A process killed with SIGKILL frees
// its UDP ports at once but leaves its shared-memory port in /dev/shm, and a process that
// takes the same id reopens that port and can receive nothing through it (the peers keep
// writing to the killed process's queue; eProsima/Fast-DDS#5053). A lease takes the lowest id
// 0 .. max_id that
//   - no live flexarm process holds: an flock on <shm_dir>/flexarm_participant_<domain>_<id>
//     (the kernel drops the lock of a dead process; the file stays, a few bytes);
//   - has no listener lock <shm_dir>/fastrtps_port<P>_el of a Fast DDS shared-memory port for
//     its metatraffic or user unicast port P = 7400 + 250 domain + {10, 11} + 2 id: Fast DDS
//     holds that flock while a participant listens on the port and removes the file when it
//     closes the port; a file left behind is a killed process's (`fastdds shm clean` removes
//     those). The port file itself stays after a normal exit, and reusing it then is fine;
//   - has both UDP ports free (another DDS implementation may use them without shared memory);
//   - was not given up on in this process (give_up(): Fast DDS 2.9 keeps the id of a
//     participant whose creation failed, e.g. refused by DDS Security, reserved).
// /dev/shm is shared by every container of a host that runs with `ipc: host`
// (deploy/docker-compose.yml), so the choice holds across containers too.
#include <optional>
#include <string>

namespace flexarm::dds {

class ParticipantIdLease {
 public:
  // The lease of the lowest usable id, or nullopt when every id 0 .. max_id is taken (the
  // caller then leaves the choice to Fast DDS). `domain_id` 0 .. 232, `max_id` 0 .. 119
  // (Fast DDS's port formula); throws std::invalid_argument naming the value otherwise.
  // Never throws for file-system errors: an id whose lock file cannot be opened is skipped.
  static std::optional<ParticipantIdLease> acquire(int domain_id, int max_id = 119,
                                                   const std::string& shm_dir = "/dev/shm");

  ParticipantIdLease(ParticipantIdLease&& other) noexcept;
  ParticipantIdLease& operator=(ParticipantIdLease&& other) noexcept;
  ParticipantIdLease(const ParticipantIdLease&) = delete;
  ParticipantIdLease& operator=(const ParticipantIdLease&) = delete;
  ~ParticipantIdLease();  // releases the lock

  int id() const noexcept { return id_; }
  // This process will not take the id again (its participant could not be created). Never
  // throws.
  void give_up() noexcept;

 private:
  ParticipantIdLease(int domain_id, int id, int fd) noexcept
      : domain_id_(domain_id), id_(id), fd_(fd) {}
  int domain_id_ = 0;
  int id_ = -1;
  int fd_ = -1;
};

}  // namespace flexarm::dds
