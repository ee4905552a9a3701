#include "ilc/experiment_design.hpp"

namespace flexarm {

ExperimentDesign designExperiment(const ExperimentConfig& cfg) {
  ExperimentDesign d;
  d.N = cfg.trialSamples();
  d.lqg = designLqg(cfg.model, cfg.sample_time, cfg.lqg);
  d.reference = sampleSCurve(cfg.reference, cfg.sample_time);
  d.ref_in = d.reference.angle.head(d.N);
  d.ref_out = d.reference.angle.tail(d.N);
  d.closed_loop = composeClosedLoop(cfg.model, cfg.sample_time, d.lqg);
  d.arm = liftClosedLoop(d.closed_loop, d.closed_loop.C_arm, d.N);
  const ArmEstimatorParams ep = estimatorParams(cfg);
  d.arm_estimate = liftClosedLoop(
      d.closed_loop, accelerometerEstimateRow(d.closed_loop, ep.r, ep.Ja / ep.k), d.N);
  IlcWeights w;
  w.lambda = cfg.ilc.lambda;
  w.rho = cfg.ilc.rho;
  d.ilc = std::make_shared<const LiftedIlc>(d.arm.Tu, w);
  return d;
}

IlcPrediction predictNominal(const ExperimentDesign& d, int iterations, bool learn_on_estimate) {
  const LiftedChannel& learn = learn_on_estimate ? d.arm_estimate : d.arm;
  IlcPlantChannels ch{learn.Tu, learn.Tr, d.arm.Tu, d.arm.Tr};
  return predictIlc(*d.ilc, ch, d.ref_in, d.ref_out, iterations);
}

}  // namespace flexarm
