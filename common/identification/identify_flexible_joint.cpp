#include "identification/identify_flexible_joint.hpp"

#include <cmath>

namespace flexarm {

IdentificationResult identifyFlexibleJoint(const IdentificationData& record,
                                           const FlexibleJointParams& initial,
                                           const IdentificationOptions& options) {
  const PreparedData data = prepareIdentificationData(record, options.remove_means);
  IdentificationResult r;
  r.sample_time = record.T;
  r.u_mean = data.u_mean;
  r.y_mean = data.y_mean;
  r.estimation_samples = data.estimation.size();
  r.validation_samples = data.validation.size();
  r.estimate = estimateGreyBox(data.estimation, initial, options.pem);

  const GreyBoxModel& m = r.estimate.model;
  r.validation = simulationFit(m.params, m.input_offset, data.validation);
  GreyBoxModel on_validation = m;
  on_validation.x0 = r.validation.x0;
  r.validation_residuals =
      greyBoxPredictionErrors(on_validation, r.estimate.focus, data.validation, false).eps;
  r.whiteness = whitenessTest(r.validation_residuals, options.max_lag, options.confidence_z);
  r.cross_correlation = inputResidualTest(data.validation.u, r.validation_residuals,
                                          options.max_lag, options.confidence_z);
  const Eigen::VectorXd omega =
      options.bode_omega.size() > 0
          ? options.bode_omega
          : logFrequencyGrid(0.5, 3.14159265358979323846 / record.T, 200);
  r.bode = bodeData(m.params, record.T, omega);
  return r;
}

}  // namespace flexarm
