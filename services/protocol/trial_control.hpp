#pragma once
// The one way to build a TrialControl: the supervisor, the identifier, flexarm-inject and the
// tests all send the same five fields.
#include <cstdint>

#include "flexarm_idl/flexarm.h"
#include "protocol/trial_follower.hpp"

namespace flexarm::protocol {

// A command `kind` for attempt `id` of plant `plant_id`, whose trial has `samples` samples,
// for `purpose` in learning iteration `iteration` (< 0 given: the trial's own number, as for
// every trial of a law without adjoint trials). No check: a sender that forges a bad control
// for a test gets exactly what it asked for (checkTrialControl() in record_checks.hpp says
// whether it is well formed). Never throws.
ilc::TrialControl trialControl(std::uint32_t plant_id, const AttemptId& id,
                               ilc::TrialCommandKind kind, std::uint32_t samples,
                               ilc::TrialPurpose purpose = ilc::TRIAL_LEARNING,
                               std::int32_t iteration = -1);

}  // namespace flexarm::protocol
