#pragma once
// Identification records generated in-test: a PRBS through the rig simulator, open loop or
// around u = u_prbs - kp theta_m, recorded as the plant service records them (theta_m measured
// at t, then the applied u(t) held over [t, t+1)).
#include <gtest/gtest.h>
#include <Eigen/Dense>

#include <cmath>

#include "config/experiment_config.hpp"
#include "identification/identification_data.hpp"
#include "identification/prbs_signal.hpp"
#include "model/rig_simulator.hpp"

namespace flexarm::testing {

// The report's sample time (Table 1).
inline constexpr double kT = 0.016;

// |estimate / truth - 1|: the relative error of an estimated parameter.
inline double relErr(double estimate, double truth) { return std::abs(estimate / truth - 1.0); }

// The five estimated parameters within `tol` of the truth, relative, b within `tol_b` (the
// damping is the least excited: a PRBS puts little energy near the resonance); Jm and r are
// known, not estimated, so they must be equal.
inline void expectParamsNear(const FlexibleJointParams& est, const FlexibleJointParams& truth,
                             double tol, double tol_b) {
  EXPECT_LT(relErr(est.Ja, truth.Ja), tol) << "Ja " << est.Ja;
  EXPECT_LT(relErr(est.k, truth.k), tol) << "k " << est.k;
  EXPECT_LT(relErr(est.b, truth.b), tol_b) << "b " << est.b;
  EXPECT_LT(relErr(est.f, truth.f), tol) << "f " << est.f;
  EXPECT_LT(relErr(est.ktau, truth.ktau), tol) << "ktau " << est.ktau;
  EXPECT_EQ(est.Jm, truth.Jm);
  EXPECT_EQ(est.r, truth.r);
}

inline IdentificationData rigRecord(const SimulatorSettings& settings, double T, int n,
                                    const PrbsSpec& prbs, double kp = 0.0) {
  RigSimulator sim(settings, T);
  sim.reset(kIdentificationTrial);
  PrbsSignal input(prbs);
  IdentificationData d;
  d.T = T;
  d.u.resize(n);
  d.y.resize(n);
  for (int t = 0; t < n; ++t) {
    const RigMeasurement m = sim.measure();
    d.y(t) = m.theta_m;
    d.u(t) = sim.apply(input.next() - kp * m.theta_m);
  }
  return d;
}

// The paper's plant (report Table 1) with the default imperfections of the simulated rig
// (4096-count encoders, Coulomb friction 0.002 N m, saturation 10 V), or none.
inline SimulatorSettings paperRig(bool imperfections) {
  SimulatorSettings s;
  s.plant = FlexibleJointParams{};
  s.imperfections = imperfections;
  return s;
}

inline FlexibleJointParams scaled(const FlexibleJointParams& p, double factor) {
  FlexibleJointParams q = p;
  q.Ja *= factor;
  q.k *= factor;
  q.b *= factor;
  q.f *= factor;
  q.ktau *= factor;
  return q;
}

}  // namespace flexarm::testing
