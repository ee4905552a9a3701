#include "flexarm_idl/names.hpp"

namespace ilc {

const char* name(TrialCommandKind c) noexcept {
  switch (c) {
    case TRIAL_START: return "start";
    case TRIAL_STOP: return "stop";
    case TRIAL_ABORT: return "abort";
    case TRIAL_RESET: return "reset";
    case EXPERIMENT_DONE: return "experiment_done";
  }
  return "unknown";
}

const char* name(TrialPurpose p) noexcept {
  switch (p) {
    case TRIAL_LEARNING: return "learning";
    case TRIAL_ADJOINT: return "adjoint";
  }
  return "unknown";
}

const char* name(TrialPhase p) noexcept {
  switch (p) {
    case PHASE_IDLE: return "idle";
    case PHASE_RESETTING: return "resetting";
    case PHASE_READY: return "ready";
    case PHASE_RUNNING: return "running";
    case PHASE_COMPLETED: return "completed";
    case PHASE_ABORTED: return "aborted";
  }
  return "unknown";
}

const char* name(ServiceRole r) noexcept {
  switch (r) {
    case ROLE_PLANT: return "plant";
    case ROLE_ESTIMATOR: return "estimator";
    case ROLE_CONTROLLER: return "controller";
    case ROLE_LEARNER: return "learner";
    case ROLE_RECORDER: return "recorder";
    case ROLE_SUPERVISOR: return "supervisor";
    case ROLE_IDENTIFIER: return "identifier";
  }
  return "unknown";
}

const char* name(TrialOutcome o) noexcept {
  switch (o) {
    case TRIAL_COMPLETED: return "completed";
    case TRIAL_ABORTED: return "aborted";
  }
  return "unknown";
}

}  // namespace ilc
