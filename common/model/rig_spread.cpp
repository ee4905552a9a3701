#include "model/rig_spread.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace flexarm {
namespace {

// splitmix64 (Steele, Lea, Flood 2014): a 64-bit state advanced by the golden-ratio increment,
// each output a bijective mix of the state.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t state) noexcept : state_(state) {}
  std::uint64_t next() noexcept {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // Uniform in [-1, 1): the top 53 bits as a multiple of 2^-52, minus 1.
  double symmetric() noexcept { return static_cast<double>(next() >> 11) * 0x1.0p-52 - 1.0; }

 private:
  std::uint64_t state_;
};

}  // namespace

FlexibleJointParams rigPlant(const FlexibleJointParams& nominal, double spread, std::uint64_t seed,
                             std::uint32_t rig) {
  if (!(spread >= 0.0 && spread < 1.0)) {
    std::ostringstream msg;
    msg.precision(17);
    msg << "rigPlant: spread = " << spread << ": must be in [0, 1)";
    throw std::invalid_argument(msg.str());
  }
  if (spread == 0.0) return nominal;
  // One stream per (seed, rig): the rig number goes through one mixing step of its own, so
  // neighbouring rigs' streams share nothing.
  SplitMix64 rig_mix(static_cast<std::uint64_t>(rig));
  SplitMix64 g(seed ^ rig_mix.next());
  FlexibleJointParams p = nominal;
  for (double* v : {&p.Ja, &p.k, &p.b, &p.f, &p.ktau}) *v *= 1.0 + spread * g.symmetric();
  return p;
}

std::uint64_t rigSeed(std::uint64_t seed, std::uint32_t rig) noexcept {
  return seed + static_cast<std::uint64_t>(rig);
}

SimulatorSettings rigSettings(const SimulatorSettings& settings, std::uint32_t rig) {
  SimulatorSettings s = settings;
  s.plant = rigPlant(settings.plant, settings.spread, settings.seed, rig);
  s.seed = rigSeed(settings.seed, rig);
  s.spread = 0.0;
  return s;
}

}  // namespace flexarm
