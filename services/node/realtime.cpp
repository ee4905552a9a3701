#include "node/realtime.hpp"

#include <sched.h>
#include <spdlog/spdlog.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace flexarm::node {

RealtimeResult enterRealtime(int priority, const std::string& service) {
  if (priority < 0 || priority > 99)
    throw std::invalid_argument("--rt-priority must be in 0 .. 99, got " +
                                std::to_string(priority));
  RealtimeResult r;
  if (priority == 0) return r;
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    r.locked = true;
  } else {
    r.locked_error = std::strerror(errno);
    spdlog::warn("{}: mlockall refused ({}): memory stays pageable", service, r.locked_error);
  }
  sched_param param{};
  param.sched_priority = priority;
  if (sched_setscheduler(0, SCHED_FIFO, &param) == 0) {
    r.fifo = true;
  } else {
    r.fifo_error = std::strerror(errno);
    spdlog::warn("{}: SCHED_FIFO {} refused ({}): running with the default policy", service,
                 priority, r.fifo_error);
  }
  if (r.fifo || r.locked)
    spdlog::info("{}: {}{}{}", service, r.fifo ? "SCHED_FIFO " + std::to_string(priority) : "",
                 r.fifo && r.locked ? ", " : "", r.locked ? "memory locked" : "");
  return r;
}

}  // namespace flexarm::node
