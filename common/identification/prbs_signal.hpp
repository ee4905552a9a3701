#pragma once
/// @file
/// The identification input of report §3: a pseudo-random binary signal (PRBS) that switches
/// between +amplitude and -amplitude.
///
///   u(0) = +a;   u(t) = -u(t-1) with probability p, u(t-1) otherwise (t >= 1)
///
/// The change probability p sets the spectrum: the signal is a random telegraph with
/// autocorrelation a^2 (1 - 2p)^|tau|, so its power is flat up to about w = 2p / T [rad/s]
/// and falls as 1/w^2 above (p = 0.5 is white). The mean hold time is T / p.
///
/// Random numbers: std::mt19937_64 seeded by std::seed_seq from (seed, a tag word), and
/// uniforms from its top 53 bits. Both are fully specified by the C++ standard and this file,
/// so a seed gives the same signal on every platform and standard library.
/// Numerics only; not thread-safe (one owner).

#include <Eigen/Dense>
#include <cstdint>
#include <random>

namespace flexarm {

struct PrbsSpec {
  double amplitude = 1.0;           ///< a [V], > 0
  double change_probability = 0.3;  ///< p, in (0, 1]
  std::uint64_t seed = 1;
};

class PrbsSignal {
 public:
  /// Throws std::invalid_argument naming the field: "amplitude" (finite, > 0),
  /// "change_probability" (in (0, 1]).
  explicit PrbsSignal(const PrbsSpec& spec);

  /// u(t) for the next t (0, 1, ...).
  double next() noexcept;

  /// Back to t = 0: the same sequence again.
  void reset() noexcept;

  /// u(0) .. u(n-1) of a fresh signal with `spec`. Throws as the constructor does, and
  /// std::invalid_argument when n < 0.
  static Eigen::VectorXd sequence(const PrbsSpec& spec, Eigen::Index n);

  const PrbsSpec& spec() const noexcept { return spec_; }

 private:
  double uniform() noexcept;  ///< in [0, 1)

  PrbsSpec spec_;
  std::mt19937_64 rng_;
  double level_ = 0.0;
  bool started_ = false;
};

}  // namespace flexarm
