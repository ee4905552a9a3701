#pragma once
/// @file
/// The identification of report §3 from one record, end to end:
///   1. means removed, record split into estimation and validation halves
///      (prepareIdentificationData);
///   2. grey-box prediction-error estimate on the estimation half (estimateGreyBox);
///   3. validation on the other half: simulation fit with the initial state estimated
///      (simulationFit), residual whiteness and input-residual cross-correlation of the
///      model's prediction errors there (with the estimated K for focus prediction, the
///      output errors for focus simulation), started from the same initial state;
///   4. Bode data of the estimate, u -> theta_m and u -> theta_a.
/// Numerics only: no DDS, no logging.

#include <Eigen/Dense>

#include "identification/grey_box_pem.hpp"
#include "identification/identification_data.hpp"
#include "identification/model_validation.hpp"
#include "model/flexible_joint.hpp"

namespace flexarm {

struct IdentificationOptions {
  GreyBoxOptions pem;
  bool remove_means = true;
  int max_lag = 25;            ///< correlation tests over lags up to this
  double confidence_z = 2.58;  ///< 99 %
  /// Bode grid [rad/s]; empty: 200 points from 0.5 rad/s to pi / T.
  Eigen::VectorXd bode_omega;
};

struct IdentificationResult {
  GreyBoxEstimate estimate;
  double sample_time = 0.0;  ///< T of the record [s]
  double u_mean = 0.0;  ///< removed from u [V]
  double y_mean = 0.0;  ///< removed from theta_m [rad]
  Eigen::Index estimation_samples = 0;
  Eigen::Index validation_samples = 0;
  SimulationFit validation;              ///< on the validation half
  Eigen::VectorXd validation_residuals;  ///< prediction errors on the validation half
  CorrelationTest whiteness;
  CorrelationTest cross_correlation;
  BodeData bode;
};

/// Runs steps 1-4 on `record` from `initial` (the start of Ja, k, b, f, ktau; Jm, r fixed).
/// Throws what prepareIdentificationData, estimateGreyBox, simulationFit, the tests and
/// bodeData throw (std::invalid_argument for bad data or options, std::runtime_error).
IdentificationResult identifyFlexibleJoint(const IdentificationData& record,
                                           const FlexibleJointParams& initial,
                                           const IdentificationOptions& options);

}  // namespace flexarm
