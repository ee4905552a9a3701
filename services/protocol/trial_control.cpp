#include "protocol/trial_control.hpp"

namespace flexarm::protocol {

ilc::TrialControl trialControl(std::uint32_t plant_id, const AttemptId& id,
                               ilc::TrialCommandKind kind, std::uint32_t samples,
                               ilc::TrialPurpose purpose, std::int32_t iteration) {
  ilc::TrialControl c;
  c.plant_id(plant_id);
  c.trial(id.trial);
  c.attempt(id.attempt);
  c.command(kind);
  c.samples(samples);
  c.purpose(purpose);
  c.iteration(iteration < 0 ? id.trial : iteration);
  return c;
}

}  // namespace flexarm::protocol
