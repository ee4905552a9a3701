#pragma once
// The rigs of a lab differ: rig P of a run (its plant id) gets its own true plant, drawn
// around the nominal one, and its own noise seed. Deterministic: the same (settings, P) gives
// the same rig, bit for bit, on every machine (the generator is splitmix64, written out here,
// not a standard-library distribution whose algorithm may change).
#include <cstdint>

#include "model/flexible_joint.hpp"
#include "model/rig_simulator.hpp"

namespace flexarm {

/// The true plant of rig `rig`: each of Ja, k, b, f, ktau is the nominal value times
/// (1 + spread u), u uniform in [-1, 1), five draws from (seed, rig); Jm and r are the
/// nominal ones (the motor and the gear are the same part on every rig). spread == 0 returns
/// `nominal` exactly.
/// Precondition: 0 <= spread < 1. Throws std::invalid_argument naming "spread" and its value
/// otherwise (also for NaN).
FlexibleJointParams rigPlant(const FlexibleJointParams& nominal, double spread, std::uint64_t seed,
                             std::uint32_t rig);

/// The noise seed of rig `rig`: seed + rig (rig 0 keeps the configured seed, so a run of one
/// rig is what it was before rigs differed). seed <= 2^53 (the config's bound), so it cannot
/// overflow.
std::uint64_t rigSeed(std::uint64_t seed, std::uint32_t rig) noexcept;

/// `settings` for rig `rig`: plant = rigPlant(plant, spread, seed, rig), seed = rigSeed(seed,
/// rig) and spread = 0 (the rig is drawn; drawing it again changes nothing). Every other field
/// is kept. Throws what rigPlant throws.
SimulatorSettings rigSettings(const SimulatorSettings& settings, std::uint32_t rig);

}  // namespace flexarm
