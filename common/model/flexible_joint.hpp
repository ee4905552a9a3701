#pragma once
/// @file
/// The flexible-joint arm of the report (eqs. 1-4): a motor inertia Jm behind a gearbox of
/// ratio r, a torsional spring k with damping b to the arm inertia Ja, viscous motor friction f
/// and motor torque constant ktau.
///
/// State x = [theta_a, dtheta_a, theta_m, dtheta_m] (arm angle, arm rate, motor angle, motor
/// rate), input u [V], measured output y = theta_m.

#include <Eigen/Dense>
#include <string>

namespace flexarm {

/// Physical parameters. Defaults: Table 1 of the report, with Jm and r from the data sheet.
struct FlexibleJointParams {
  double Ja = 0.0991;    ///< arm inertia [kg m^2]
  double k = 35.1;       ///< spring constant [N m / rad]
  double b = 0.0924;     ///< spring damping [N m s / rad]
  double f = 0.0713;     ///< viscous motor friction [N m s / rad]
  double ktau = 0.122;   ///< motor torque constant [N m / V]
  double Jm = 0.0021;    ///< motor inertia [kg m^2]
  double r = 5.0;        ///< gear ratio [-]

  /// Throws std::invalid_argument naming the first parameter that is not finite and > 0.
  void validate() const;
};

/// The continuous model x' = A x + B u with the outputs the project uses.
/// Sizes: A 4x4, B 4x1, each C a 1x4 row.
struct FlexibleJointModel {
  Eigen::Matrix4d A;
  Eigen::Vector4d B;
  Eigen::RowVector4d C_motor;    ///< y = theta_m (the measured output of eq. 4)
  Eigen::RowVector4d C_arm;      ///< theta_a
  Eigen::RowVector4d C_arm_acc;  ///< d2theta_a/dt2 = A.row(1) x (no direct feed from u)
};

/// Builds the model of method.md §1. Throws std::invalid_argument if params.validate() does.
FlexibleJointModel flexibleJointModel(const FlexibleJointParams& params);

/// The disturbance input of a torque on the arm [N m]: [0, 1/Ja, 0, 0]^T.
/// Throws std::invalid_argument if params.validate() does.
Eigen::Vector4d armTorqueInput(const FlexibleJointParams& params);

}  // namespace flexarm
