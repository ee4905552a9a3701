#pragma once
/// @file
/// The arm-angle reference of report Fig. 5: at rest, constant acceleration +a for accel_time,
/// then -a for accel_time, at rest to the end of the trial. Velocity is a triangle, the angle
/// an S-curve from 0 to final_angle; a = final_angle / accel_time^2.

#include <Eigen/Dense>

namespace flexarm {

struct SCurveSpec {
  double final_angle = 1.5;   ///< [rad]
  double rest_before = 0.5;   ///< [s] at rest before the motion starts
  double accel_time = 2.0;    ///< [s] length of each of the two acceleration phases
  double duration = 6.0;      ///< [s] trial length; samples t = 0 .. duration / T

  /// Throws std::invalid_argument naming the field when a value is not finite, final_angle is
  /// 0, rest_before < 0, accel_time <= 0, duration <= 0, or the motion does not fit
  /// (rest_before + 2 accel_time > duration).
  void validate() const;
};

struct SCurve {
  Eigen::VectorXd angle;         ///< N + 1 samples at t = kT, k = 0 .. N [rad]
  Eigen::VectorXd velocity;      ///< [rad/s]
  Eigen::VectorXd acceleration;  ///< [rad/s^2], +a, -a or 0 (a switch instant counts as 0)
  double a = 0.0;                ///< peak acceleration [rad/s^2]
};

/// The continuous S-curve evaluated at t = kT.
double sCurveAngle(const SCurveSpec& spec, double t) noexcept;

/// Samples the S-curve at t = kT, k = 0 .. N, N = round(duration / T).
/// Throws std::invalid_argument if spec.validate() does, if T is not finite and > 0, or if T
/// does not divide the duration (|duration / T - N| > 1e-9 N).
SCurve sampleSCurve(const SCurveSpec& spec, double T);

/// N = duration / T, checked as in sampleSCurve.
int trialSamples(double duration, double T);

}  // namespace flexarm
