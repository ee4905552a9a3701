#pragma once
// Readable names of the IDL's enums, for logs and the run database ("reset", "ready", "plant").
#include "flexarm_idl/flexarm.h"

namespace ilc {

const char* name(TrialCommandKind c) noexcept;
const char* name(TrialPhase p) noexcept;
const char* name(ServiceRole r) noexcept;
const char* name(TrialOutcome o) noexcept;
const char* name(TrialPurpose p) noexcept;  // "learning", "adjoint"


}  // namespace ilc
