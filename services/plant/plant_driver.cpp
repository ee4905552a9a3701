#include "plant/plant_driver.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace flexarm::plant {
namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;

[[noreturn]] void invalid(const char* field, const char* rule, double value) {
  std::ostringstream msg;
  msg << "RigIoMapping: " << field << " must be " << rule << ", got " << value;
  throw std::invalid_argument(msg.str());
}

void requirePositive(const char* field, double value) {
  if (!std::isfinite(value) || value <= 0.0) invalid(field, "finite and > 0", value);
}

}  // namespace

void RigIoMapping::validate() const {
  if (motor_counts_per_rev <= 0) invalid("motor_counts_per_rev", "> 0", motor_counts_per_rev);
  if (arm_counts_per_rev <= 0) invalid("arm_counts_per_rev", "> 0", arm_counts_per_rev);
  if (motor_sign != 1.0 && motor_sign != -1.0) invalid("motor_sign", "+1 or -1", motor_sign);
  if (arm_sign != 1.0 && arm_sign != -1.0) invalid("arm_sign", "+1 or -1", arm_sign);
  requirePositive("gear_on_encoder", gear_on_encoder);
  requirePositive("accel_gain", accel_gain);
  if (!std::isfinite(accel_offset_v)) invalid("accel_offset_v", "finite", accel_offset_v);
  requirePositive("amplifier_gain", amplifier_gain);
  requirePositive("amplifier_limit_v", amplifier_limit_v);
}

double RigIoMapping::motorAngle(std::int64_t counts) const noexcept {
  return motor_sign * gear_on_encoder * static_cast<double>(counts) * kTwoPi /
         static_cast<double>(motor_counts_per_rev);
}

double RigIoMapping::armAngle(std::int64_t counts) const noexcept {
  return arm_sign * static_cast<double>(counts) * kTwoPi / static_cast<double>(arm_counts_per_rev);
}

double RigIoMapping::armAcceleration(double volts) const noexcept {
  return (volts - accel_offset_v) * accel_gain;
}

double RigIoMapping::dacVolts(double u) const noexcept {
  return std::clamp(u, -amplifier_limit_v, amplifier_limit_v) / amplifier_gain;
}

SimulatedPlantDriver::SimulatedPlantDriver(const SimulatorSettings& settings, double T)
    : sim_(settings, T) {}

PlantReading SimulatedPlantDriver::read() {
  const RigMeasurement m = sim_.measure();
  return PlantReading{m.theta_m, m.arm_acc, m.theta_a_encoder};
}

double SimulatedPlantDriver::write(double u) {
  if (!std::isfinite(u)) throw std::runtime_error("simulated rig: command is not finite");
  return sim_.apply(u);
}

std::string SimulatedPlantDriver::describe() const {
  const SimulatorSettings& s = sim_.settings();
  std::ostringstream out;
  out << "simulated rig (T = " << sim_.sampleTime() << " s, imperfections "
      << (s.imperfections ? "on" : "off");
  if (s.imperfections) {
    out << ": encoders " << s.motor_counts_per_rev << "/" << s.arm_counts_per_rev
        << " counts/rev, accelerometer noise " << s.accel_noise_std << " bias " << s.accel_bias
        << " rad/s^2, u_max " << s.u_max << " V, Coulomb " << s.coulomb_friction << " N m";
    if (sim_.frictionActive()) out << " (RK4, " << sim_.substeps() << " substeps)";
  }
  out << ", seed " << s.seed << ")";
  return out.str();
}

}  // namespace flexarm::plant
