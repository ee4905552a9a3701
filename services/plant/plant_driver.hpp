#pragma once
// PlantDriver: the I/O of one rig (real or simulated) as the plant service sees it.
//
// WHAT A RIG INTEGRATOR IMPLEMENTS
//   A class derived from PlantDriver with six members:
//     reset(k)          bring the rig to its start state for trial k and return when it is
//                       there: arm and motor at rest at the home position, encoder counters
//                       zeroed there (so both angles read 0 at t = 0), amplifier enabled at 0 V.
//                       May block (homing takes seconds); throws std::runtime_error when the
//                       rig cannot be homed.
//     read()            latch the motor encoder, the arm encoder and the accelerometer NOW and
//                       return them in SI units (see RigIoMapping for a Quanser-style rig).
//                       Must not block: it returns within a small fraction of the period T.
//     write(u)          set the motor voltage to u [V] NOW and return the voltage actually
//                       applied (after the amplifier limit). Must not block.
//     stop()            set 0 V (safe state). Called whenever a trial ends, completed or
//                       aborted, and when the plant service exits.
//     advancesOnWrite() false for a physical rig (it moves in wall time), true for a simulator.
//     describe()        one line for the log: which rig, which calibration.
//   read() and write() throw std::runtime_error on an I/O failure; the plant then aborts the
//   trial with the message as its reason.
//
// TIMING CONTRACT: the plant service owns the clock, never the driver.
//   A driver never sleeps, never waits for a time, and never samples on a schedule of its own;
//   it acts when called. Within a trial the service calls, on one thread:
//     reset(k); then for t = 0 .. N: read() at sample instant t and, for t < N, exactly one
//     write(u(t)) before the read() of t + 1; then stop().
//   --clock realtime: read() at the absolute deadlines t0 + t T and write() at the apply point
//     t0 + t T + budget T (CLOCK_MONOTONIC, clock_nanosleep TIMER_ABSTIME). The rig moves in
//     wall time, so the input over [t T, t T + budget T) is still u(t - 1): a constant input
//     delay of budget T. A physical rig must run with this clock.
//   --clock lockstep: the service calls read()/write() as soon as each command arrives, with no
//     relation to wall time. Only a driver whose time advances on write() (a simulator:
//     write(u) integrates the plant over exactly one period T with u held) can run so; the
//     service refuses lockstep for a driver with advancesOnWrite() == false.
//   A simulator models u(t) as held over the whole period [t T, (t + 1) T) in both modes.
#include <cstdint>
#include <string>

#include "config/experiment_config.hpp"
#include "model/rig_simulator.hpp"

namespace flexarm::plant {

/// One sample of the rig's sensors, in SI units.
struct PlantReading {
  double theta_m = 0.0;          ///< motor angle [rad] (motor side of the gearbox, as in the model)
  double arm_acc = 0.0;          ///< arm angular acceleration [rad/s^2]
  double theta_a_encoder = 0.0;  ///< arm angle from the arm encoder [rad] (evaluation only)
};

class PlantDriver {
 public:
  virtual ~PlantDriver() = default;

  /// Start state of trial `trial` (see the file comment). May block.
  virtual void reset(int trial) = 0;
  /// The sensors now. Must not block.
  virtual PlantReading read() = 0;
  /// Sets the motor voltage; returns the voltage applied. Must not block.
  virtual double write(double u) = 0;
  /// 0 V, safe state. Never throws.
  virtual void stop() noexcept = 0;
  /// True when time advances by one period per write() (simulation), false for a physical rig.
  virtual bool advancesOnWrite() const noexcept = 0;
  /// For logs, e.g. "simulated rig (imperfections on, seed 1)".
  virtual std::string describe() const = 0;
};

/// The mapping of a Quanser-style rig's raw I/O to the model's SI quantities. Defaults are
/// typical values of the right magnitude; a rig's calibration replaces them.
///   motor angle  theta_m = motor_sign * counts * 2 pi / motor_counts_per_rev   [rad]
///                (counts_per_rev counts quadrature edges: 1024 lines x 4 = 4096; an encoder
///                on the load side of the gearbox reads theta_m / r: use gear_on_encoder = r)
///   arm angle    theta_a = arm_sign * counts * 2 pi / arm_counts_per_rev       [rad]
///   accelerometer at radius rho from the joint, sensitivity s [V per m/s^2]:
///                arm_acc = (volts - accel_offset_v) * accel_gain,  accel_gain = 1 / (s rho)
///                [rad/s^2 per V]; accel_offset_v is the output at rest (measure it at home)
///   voltage out  dac = clamp(u, -amplifier_limit_v, amplifier_limit_v) / amplifier_gain [V]
///                (amplifier_gain: motor volts per DAC volt); the applied motor voltage is
///                dac * amplifier_gain.
struct RigIoMapping {
  int motor_counts_per_rev = 4096;
  double motor_sign = 1.0;
  double gear_on_encoder = 1.0;  ///< 1: encoder on the motor shaft; r: on the load shaft
  int arm_counts_per_rev = 4096;
  double arm_sign = 1.0;
  double accel_gain = 1.0;          ///< [rad/s^2 per V]
  double accel_offset_v = 0.0;      ///< [V]
  double amplifier_gain = 1.0;      ///< motor volts per DAC volt
  double amplifier_limit_v = 10.0;  ///< |motor voltage| limit [V]

  /// Throws std::invalid_argument naming the first field that is out of range: counts > 0,
  /// signs +-1, gear_on_encoder, accel_gain, amplifier_gain, amplifier_limit_v finite and > 0,
  /// accel_offset_v finite.
  void validate() const;

  double motorAngle(std::int64_t counts) const noexcept;
  double armAngle(std::int64_t counts) const noexcept;
  double armAcceleration(double volts) const noexcept;
  /// The DAC voltage for a motor voltage command u (clamped to the amplifier limit).
  double dacVolts(double u) const noexcept;
  /// The motor voltage a DAC voltage produces.
  double motorVolts(double dac) const noexcept { return dac * amplifier_gain; }
};

/// PlantDriver over RigSimulator: reset(k) = RigSimulator::reset(k), read() = measure(),
/// write(u) = apply(u) (advances the simulated rig by T), stop() does nothing (the simulated
/// amplifier holds no voltage between write() calls).
class SimulatedPlantDriver final : public PlantDriver {
 public:
  /// Throws std::invalid_argument as RigSimulator's constructor does.
  SimulatedPlantDriver(const SimulatorSettings& settings, double T);

  void reset(int trial) override { sim_.reset(trial); }
  PlantReading read() override;
  /// Throws std::runtime_error when u is not finite.
  double write(double u) override;
  void stop() noexcept override {}
  bool advancesOnWrite() const noexcept override { return true; }
  std::string describe() const override;

  const RigSimulator& simulator() const noexcept { return sim_; }

 private:
  RigSimulator sim_;
};

}  // namespace flexarm::plant
