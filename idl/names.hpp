#pragma once
// Readable names of the IDL's enums, for logs and the run database ("reset", "ready", "plant").
#include "flexarm_idl/flexarm.h"

namespace ilc {

const char* name(TrialCommandKind c) noexcept;
const char* name(TrialPhase p) noexcept;
const char* name(ServiceRole r) noexcept;
const char* name(TrialOutcome o) noexcept;

/// PlantTrial.reason of a trial the plant aborted because the supervisor reset it while it
/// ran ("reset to trial k while running"): the supervisor had given that attempt up already,
/// so such a record is never the outcome of the attempt under way.
inline constexpr const char* kAbortedByReset = "reset to trial ";

}  // namespace ilc
