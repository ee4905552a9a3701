#pragma once
/// @file
/// Everything the experiment computes before it runs, from one configuration: the LQG on the
/// model, the sampled reference, the closed loop (model = plant), the lifted channels, the ILC
/// design and its predicted behaviour. Shared by the design tool, the learner and the tests.

#include <Eigen/Dense>
#include <memory>

#include "config/experiment_config.hpp"
#include "control/lqg.hpp"
#include "ilc/lifted_ilc.hpp"
#include "model/closed_loop.hpp"
#include "reference/s_curve.hpp"

namespace flexarm {

struct ExperimentDesign {
  int N = 0;                   ///< samples after t = 0
  LqgDesign lqg;
  SCurve reference;            ///< N + 1 samples
  Eigen::VectorXd ref_in;      ///< r(0) .. r(N-1)
  Eigen::VectorXd ref_out;     ///< r(1) .. r(N)
  ClosedLoop closed_loop;      ///< model as plant
  LiftedChannel arm;           ///< u_ilc, ref -> theta_a
  LiftedChannel arm_estimate;  ///< u_ilc, ref -> eq. (10) estimate with the nominal Ja/k
  std::shared_ptr<const LiftedIlc> ilc;  ///< designed on `arm`
};

/// Throws ConfigError-free exceptions of the numerics: std::invalid_argument for inconsistent
/// values, std::runtime_error when a Riccati equation or a factorisation fails.
ExperimentDesign designExperiment(const ExperimentConfig& cfg);

/// Predicted max|e_k| etc. with the model as the plant; the ILC measures theta_a itself
/// (`learn_on_estimate` false) or the eq. (10) estimate (true); the error is judged on theta_a.
IlcPrediction predictNominal(const ExperimentDesign& d, int iterations, bool learn_on_estimate);

}  // namespace flexarm
