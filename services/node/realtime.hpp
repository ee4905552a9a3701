#pragma once
// Real-time scheduling for a service's loop: SCHED_FIFO and locked memory.
//
// Call enterRealtime() first thing in the service's body, before the DdsParticipant is
// created: Fast DDS 2.9 has no API for the priority of its own threads (receive, event,
// data-sharing listeners), which inherit the policy of the thread that creates them, so the
// whole process then runs SCHED_FIFO. mlockall(MCL_CURRENT | MCL_FUTURE) keeps the pages
// resident (no page fault on the loop path once touched).
//
// Each step that is not permitted (no CAP_SYS_NICE / RLIMIT_RTPRIO, no CAP_IPC_LOCK /
// RLIMIT_MEMLOCK, e.g. in a container) is logged as a warning and skipped; the service goes on
// with the default policy.
#include <string>

namespace flexarm::node {

struct RealtimeResult {
  bool fifo = false;    ///< SCHED_FIFO was set at the requested priority
  bool locked = false;  ///< mlockall succeeded
  std::string fifo_error;    ///< strerror of sched_setscheduler when it failed
  std::string locked_error;  ///< strerror of mlockall when it failed
};

/// priority: 1 .. 99 (SCHED_FIFO), or 0 to leave the scheduling alone (nothing is done).
/// Logs one info line on success and one warning per refused step (naming the reason).
/// Throws std::invalid_argument for a priority outside 0 .. 99.
RealtimeResult enterRealtime(int priority, const std::string& service);

}  // namespace flexarm::node
